"""One L3b chat call (§4.3): send a prompt (and image), time it, keep the server's metadata.

Shared by the decision reasoner and visual confirmation; never raises for a failed call.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from sasctl.vlm.errors import VlmError
from sasctl.vlm.ollama import TIMING_FIELDS
from sasctl.vlm.prompt import prompt_sha256
from sasctl.vlm.types import VlmBackend

# §4.3: low variance for consistent spatial reasoning; room for a short JSON reply.
OPTIONS: Mapping[str, Any] = {"temperature": 0.3, "num_predict": 500, "num_ctx": 16384}
# What the records keep of Ollama's reply metadata (flattened into `vlm_response`).
KEPT_TIMING = (
    *TIMING_FIELDS,
    "done_reason",
    "thinking_chars",
    "queue_local_ms",
    "queue_server_ms",
)


def tokens_per_sec(timing: Mapping[str, Any]) -> float | None:
    """eval_count / eval_duration, as the authors' records carry it."""
    n, ns = timing.get("eval_count"), timing.get("eval_duration")
    if isinstance(n, int) and isinstance(ns, int) and ns > 0:
        return round(n / (ns / 1e9), 1)
    return None


def ask(
    backend: VlmBackend,
    prompt: str,
    image: bytes | None,
    options: Mapping[str, Any],
    schema: Mapping[str, Any] | None = None,
) -> tuple[str | None, str | None, float, float, dict[str, Any]]:
    """One chat call: (reply text | None, error | None, vlm_ms, queue_ms, details)."""
    messages = [{"role": "user", "content": prompt}]
    images = [image] if image else []
    details: dict[str, Any] = {
        "prompt_chars": len(prompt),
        "image_chars": (len(image) + 2) // 3 * 4 if image else 0,  # base64 length
        "prompt_sha256": prompt_sha256(prompt),
        "options": dict(options),
        "think": getattr(backend, "think", False),
    }
    t0 = time.perf_counter()
    try:
        reply = backend.chat(messages, images, dict(options), schema)
    except VlmError as err:
        elapsed = (time.perf_counter() - t0) * 1000
        details["model"] = getattr(backend, "model", None)
        return None, str(err), elapsed, 0.0, details
    elapsed = (time.perf_counter() - t0) * 1000
    details["model"] = reply.model
    details |= {k: reply.timing[k] for k in KEPT_TIMING if k in reply.timing}
    tps = tokens_per_sec(reply.timing)
    if tps is not None:
        details["tokens_per_sec"] = tps
    # Queueing is reported apart from inference, so vlm_ms stays the model's own time.
    return reply.text, None, max(0.0, elapsed - reply.queue_ms), reply.queue_ms, details
