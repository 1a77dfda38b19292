"""The Ollama backend: one httpx client of `/api/chat` (non-streaming, structured output).

`format` is the JSON Schema of the reply (Ollama >= 0.5 structured outputs); a server that
rejects a schema there (older Ollama answers 400 or 500) is asked again with `"json"`, and
every later request uses `"json"` straight away. `keep_alive` keeps the model loaded between
rare escalations. The start-up check reads `/api/show`'s `capabilities`: a model without
`vision` gets no images (with a warning) instead of an error or a silently ignored frame.

Ollama's own timing fields (`total_duration`, `load_duration`, `prompt_eval_*`, `eval_*`, all
nanoseconds) are returned with the reply. Ollama serialises requests to a loaded model and
counts the wait inside `total_duration` but in none of the itemised durations, so the
difference is this request's queueing delay at the server (`VlmReply.queue_ms`).
"""

from __future__ import annotations

import base64
import json
import math
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import httpx

from sasctl.errors import opt
from sasctl.vlm.errors import VlmError, VlmUnavailable
from sasctl.vlm.types import VlmReply

DEFAULT_PORT = 11434
DEFAULT_TIMEOUT_S = 120.0
TIMING_FIELDS = (
    "total_duration",
    "load_duration",
    "prompt_eval_count",
    "prompt_eval_duration",
    "eval_count",
    "eval_duration",
)
# Connection-level failures where the request never reached the model: safe to send again.
RETRYABLE = (httpx.ConnectError, httpx.ConnectTimeout, httpx.RemoteProtocolError)
RETRY_PAUSE_S = 0.25
# A reply to "which node?" is a few hundred bytes; anything near this is a broken or hostile
# server, and reading it whole would cost the robot's memory.
MAX_REPLY_BYTES = 16 << 20
T = TypeVar("T")


def server_queue_ms(timing: dict[str, Any]) -> float:
    """total_duration minus the itemised durations, in ms (0 when Ollama did not say)."""
    total = timing.get("total_duration")
    if not isinstance(total, int):
        return 0.0
    parts = sum(
        v
        for k in ("load_duration", "prompt_eval_duration", "eval_duration")
        if isinstance(v := timing.get(k), int)
    )
    return max(0.0, (total - parts) / 1e6)


def _error_text(body: bytes) -> str:
    try:
        obj = json.loads(body)
    except (ValueError, RecursionError):
        return body.decode("utf-8", "replace").strip()[:200]
    if isinstance(obj, dict) and isinstance(obj.get("error"), str):
        return str(obj["error"])[:200]
    return body.decode("utf-8", "replace").strip()[:200]


def within(seconds: float, call: Callable[[], T], expired: Callable[[], None]) -> T:
    """Run `call` and return its result, or call `expired` and raise _Expired at the deadline.

    httpx's timeouts are per read: a server that trickles a byte a second, or streams chunks
    forever, never trips them. The call runs in a worker thread and the caller waits for it
    only until the deadline; `expired` then closes the worker's connection, so its next read
    fails and the thread ends instead of lingering.
    """
    box: list[Any] = []

    def work() -> None:
        try:
            box.append((True, call()))
        except BaseException as exc:  # handed to the caller's thread, never lost
            box.append((False, exc))

    worker = threading.Thread(target=work, name="sasctl-vlm-call", daemon=True)
    worker.start()
    worker.join(seconds)
    if worker.is_alive() or not box:
        expired()
        raise _Expired
    ok, value = box[0]
    if not ok:
        raise value
    result: T = value
    return result


def _rejects_schema(reply: tuple[int, bytes]) -> bool:
    # Ollama before 0.5 decodes `format` as a string: an object is a 400 (or a 500 from
    # older builds) naming `format`; anything else is a real error, not a reason to retry.
    status, raw = reply
    return status in (400, 500) and "format" in _error_text(raw).lower()


class _Expired(Exception):
    """The whole-call deadline passed."""


class OllamaBackend:
    """A VlmBackend speaking Ollama's HTTP API at `base_url` for one model.

    `timeout_s` is a deadline for each whole call (connect, headers, body), not per read.
    """

    server = "Ollama"
    hint = f"is `ollama serve` running there? ({opt('vlm')} ollama://host:port/model)"

    def __init__(
        self,
        base_url: str,
        model: str,
        *,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        think: bool | str = False,
        keep_alive: str | int | None = None,
        transport: httpx.BaseTransport | None = None,
    ) -> None:
        if not (math.isfinite(timeout_s) and timeout_s > 0):
            raise VlmError(f"VLM timeout {timeout_s!r} s must be a positive number of seconds")
        self.base_url = base_url.rstrip("/")
        self.model = model
        self.timeout_s = timeout_s
        self.think = think
        self.keep_alive = keep_alive
        self.schema_format = True  # until the server rejects a JSON Schema in `format`
        self.vision = True  # until /api/show says the model takes no images
        self.capabilities: tuple[str, ...] | None = None
        self._transport = transport
        self._lock = threading.Lock()
        self._client = self._new_client()

    def close(self) -> None:
        """Close the connection pool."""
        self._client.close()

    def _expire(self, client: httpx.Client) -> None:
        """At a deadline: drop the pool, so the abandoned call's next read fails and its thread
        ends; later calls get a fresh pool. (A call in flight on the same pool from another
        thread fails too, and is logged as a failed call: only a deadline causes this.)"""
        with self._lock:
            if self._client is client:
                self._client = self._new_client()
        client.close()

    def _new_client(self) -> httpx.Client:
        # One pooled client per backend: building one (its SSL context) costs tens of ms, which
        # would otherwise count as inference time in every call's vlm_ms.
        return httpx.Client(
            base_url=self.base_url,
            timeout=httpx.Timeout(self.timeout_s, connect=min(self.timeout_s, 10.0)),
            transport=self._transport,
            trust_env=False,
        )

    def _exchange(
        self, client: httpx.Client, method: str, path: str, body: dict[str, Any] | None
    ) -> tuple[int, bytes]:
        """One request, the body read in chunks against the deadline and the size cap."""
        deadline = time.monotonic() + self.timeout_s
        for attempt in (1, 2):
            try:
                with client.stream(method, path, json=body) as resp:
                    chunks: list[bytes] = []
                    size = 0
                    for chunk in resp.iter_bytes():
                        size += len(chunk)
                        if size > MAX_REPLY_BYTES:
                            raise VlmError(
                                f"{self.server} at {self.base_url} sent more than "
                                f"{MAX_REPLY_BYTES >> 20} MiB; not a reply to a node question"
                            )
                        if time.monotonic() > deadline:
                            raise _Expired
                        chunks.append(chunk)
                    return resp.status_code, b"".join(chunks)
            except RETRYABLE as exc:
                if attempt == 2 or time.monotonic() + RETRY_PAUSE_S > deadline:
                    raise VlmUnavailable(
                        f"cannot reach {self.server} at {self.base_url} "
                        f"({type(exc).__name__}: {exc}); {self.hint}"
                    ) from None
                time.sleep(RETRY_PAUSE_S)
            except httpx.TimeoutException:
                raise _Expired from None
            except httpx.HTTPError as exc:
                raise VlmError(
                    f"{self.server} at {self.base_url}: {type(exc).__name__}: {exc}"
                ) from None
        raise AssertionError("unreachable")

    def _send(
        self, method: str, path: str, body: dict[str, Any] | None = None
    ) -> tuple[int, bytes]:
        client = self._client
        try:
            return within(
                self.timeout_s,
                lambda: self._exchange(client, method, path, body),
                lambda: self._expire(client),
            )
        except _Expired:
            raise VlmError(
                f"{self.server} at {self.base_url} did not answer within {self.timeout_s:g} s "
                f"(the deadline covers the whole call; raise {opt('vlm_timeout')}, or check the "
                "server's load)"
            ) from None

    def _check(self, reply: tuple[int, bytes]) -> dict[str, Any]:
        status, raw = reply
        if status == 404:
            why = _error_text(raw)
            if "not found" in why.lower():
                raise VlmUnavailable(
                    f"model {self.model!r} is not pulled on {self.base_url} ({why}); "
                    f"run `ollama pull {self.model}` there"
                )
            raise VlmError(
                f"{self.server} at {self.base_url} answered 404 ({why}); is this {self.server}?"
            )
        if status != 200:
            raise VlmError(
                f"{self.server} at {self.base_url} answered HTTP {status}: {_error_text(raw)}"
            )
        try:
            # The standard library's parser, so an absurd number (eval_count 10^30) arrives as
            # what it is and the audit writer flags it; nesting too deep is a bad reply.
            body = json.loads(raw)
        except (ValueError, RecursionError):
            raise VlmError(
                f"{self.server} at {self.base_url} sent a reply that is not JSON"
            ) from None
        if not isinstance(body, dict):
            raise VlmError(
                f"{self.server} at {self.base_url} sent a reply that is not a JSON object"
            )
        return body

    def request_body(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The exact /api/chat body: images (base64) ride on the last user message."""
        msgs = [dict(m) for m in messages]
        if images and self.vision:
            last = max(i for i, m in enumerate(msgs) if m.get("role") == "user")
            msgs[last]["images"] = [base64.b64encode(img).decode("ascii") for img in images]
        body: dict[str, Any] = {
            "model": self.model,
            "messages": msgs,
            "format": dict(schema) if schema is not None and self.schema_format else "json",
            "stream": False,
            "think": self.think,
            "options": dict(options),
        }
        if self.keep_alive is not None:
            body["keep_alive"] = self.keep_alive
        return body

    def chat(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> VlmReply:
        """One non-streaming chat turn; the reply text plus Ollama's timing fields."""
        body = self._check(self._post_chat("/api/chat", messages, images, options, schema))
        msg = body.get("message")
        content = msg.get("content") if isinstance(msg, dict) else None
        if not isinstance(content, str):
            raise VlmError(f"{self.server} at {self.base_url} sent a reply with no message.content")
        timing: dict[str, Any] = {k: body[k] for k in TIMING_FIELDS if isinstance(body.get(k), int)}
        if isinstance(body.get("done_reason"), str):
            timing["done_reason"] = body["done_reason"]
        if isinstance(msg, dict) and isinstance(msg.get("thinking"), str) and msg["thinking"]:
            timing["thinking_chars"] = len(msg["thinking"])
        model = body.get("model") if isinstance(body.get("model"), str) else self.model
        return VlmReply(
            text=content, model=str(model), timing=timing, queue_ms=server_queue_ms(timing)
        )

    def rejects_schema(self, reply: tuple[int, bytes]) -> bool:
        """The server refused the reply schema (this API's field for it), not the request."""
        return _rejects_schema(reply)

    def _post_chat(
        self,
        path: str,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None,
    ) -> tuple[int, bytes]:
        """POST a chat; a server that rejects the schema is asked again in plain JSON mode."""
        reply = self._send("POST", path, self.request_body(messages, images, options, schema))
        if schema is not None and self.schema_format and self.rejects_schema(reply):
            self.schema_format = False  # and for every later request
            reply = self._send("POST", path, self.request_body(messages, images, options))
        return reply

    def vision_warning(self) -> str | None:
        """One line for a model the server says takes no images, else None."""
        if self.vision:
            return None
        caps = ", ".join(self.capabilities or ()) or "none listed"
        return (
            f"model {self.model!r} on {self.base_url} takes no images (capabilities: {caps}): "
            "camera frames are not sent, so L3b decides from text and visual confirmation "
            "cannot see; use a vision model (e.g. qwen3.5:4b) for the paper's L3b"
        )

    def preflight(self) -> dict[str, Any]:
        """Check the server answers and the model is pulled; return 2.1 startup provenance."""
        version = self._check(self._send("GET", "/api/version")).get("version")
        show = self._check(self._send("POST", "/api/show", {"model": self.model}))
        raw_details = show.get("details")
        details: dict[str, Any] = raw_details if isinstance(raw_details, dict) else {}
        digest = None
        tags = self._check(self._send("GET", "/api/tags")).get("models")
        if isinstance(tags, list):
            wanted = {self.model, f"{self.model}:latest"}
            for m in tags:
                if isinstance(m, dict) and (m.get("name") in wanted or m.get("model") in wanted):
                    digest = m.get("digest") if isinstance(m.get("digest"), str) else None
        caps = show.get("capabilities")
        # Ollama before 0.6 lists no capabilities: then nothing is known and images are sent.
        if isinstance(caps, list) and "vision" not in caps:
            self.vision = False
            self.capabilities = tuple(c for c in caps if isinstance(c, str))
        return {
            "vlm_model": self.model,
            "ollama_version": version if isinstance(version, str) else None,
            "vlm_model_digest": digest,
            "vlm_quantization": details.get("quantization_level")
            if isinstance(details.get("quantization_level"), str)
            else None,
        }
