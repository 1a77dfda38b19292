"""A per-process limit on concurrent VLM calls; the wait for a slot is measured, not hidden."""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Mapping
from typing import Any

from sasctl.vlm.types import VlmBackend, VlmReply


class LimitedBackend:
    """Wraps a backend so that at most `limit` calls are in flight in this process.

    `VlmReply.queue_ms` becomes this process's wait for a slot plus whatever queueing the
    server reported; both parts are kept in `timing` (`queue_local_ms`, `queue_server_ms`).
    """

    def __init__(self, inner: VlmBackend, limit: int = 1) -> None:
        if limit < 1:
            raise ValueError("limit must be at least 1")
        self.inner = inner
        self.limit = limit
        self._slots = threading.BoundedSemaphore(limit)

    @property
    def model(self) -> str:
        """The wrapped backend's model name."""
        return str(getattr(self.inner, "model", "unknown"))

    @property
    def think(self) -> bool | str:
        """The wrapped backend's thinking setting (False when it has none)."""
        think: bool | str = getattr(self.inner, "think", False)
        return think

    def chat(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> VlmReply:
        """Wait for a slot, then call the wrapped backend."""
        asked = time.perf_counter()
        with self._slots:
            waited_ms = (time.perf_counter() - asked) * 1000
            reply = self.inner.chat(messages, images, options, schema)
        timing = dict(reply.timing)
        timing["queue_local_ms"] = round(waited_ms, 3)
        timing["queue_server_ms"] = round(reply.queue_ms, 3)
        return dataclasses.replace(reply, timing=timing, queue_ms=waited_ms + reply.queue_ms)
