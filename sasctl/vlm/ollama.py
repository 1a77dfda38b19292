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
import time
from collections.abc import Mapping
from typing import Any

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


def _error_text(resp: httpx.Response) -> str:
    try:
        body = resp.json()
    except ValueError:
        return resp.text.strip()[:200]
    if isinstance(body, dict) and isinstance(body.get("error"), str):
        return str(body["error"])
    return resp.text.strip()[:200]


def _rejects_schema(resp: httpx.Response) -> bool:
    # Ollama before 0.5 decodes `format` as a string: an object is a 400 (or a 500 from
    # older builds) naming `format`; anything else is a real error, not a reason to retry.
    return resp.status_code in (400, 500) and "format" in _error_text(resp).lower()


class OllamaBackend:
    """A VlmBackend speaking Ollama's HTTP API at `base_url` for one model."""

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
        self.base_url = base_url.rstrip("/")
        self.model = model
        self.timeout_s = timeout_s
        self.think = think
        self.keep_alive = keep_alive
        self.schema_format = True  # until the server rejects a JSON Schema in `format`
        self.vision = True  # until /api/show says the model takes no images
        self.capabilities: tuple[str, ...] | None = None
        self._client = httpx.Client(
            base_url=self.base_url,
            timeout=httpx.Timeout(timeout_s, connect=min(timeout_s, 10.0)),
            transport=transport,
        )

    def close(self) -> None:
        """Close the connection pool."""
        self._client.close()

    def _send(self, method: str, path: str, body: dict[str, Any] | None = None) -> httpx.Response:
        for attempt in (1, 2):
            try:
                return self._client.request(method, path, json=body)
            except RETRYABLE as exc:
                if attempt == 2:
                    raise VlmUnavailable(
                        f"cannot reach {self.server} at {self.base_url} "
                        f"({type(exc).__name__}: {exc}); {self.hint}"
                    ) from None
                time.sleep(RETRY_PAUSE_S)
            except httpx.TimeoutException:
                raise VlmUnavailable(
                    f"{self.server} at {self.base_url} did not answer within "
                    f"{self.timeout_s:g} s (raise {opt('vlm_timeout')}, or check the server's load)"
                ) from None
            except httpx.HTTPError as exc:
                raise VlmError(
                    f"{self.server} at {self.base_url}: {type(exc).__name__}: {exc}"
                ) from None
        raise AssertionError("unreachable")

    def _check(self, resp: httpx.Response) -> dict[str, Any]:
        if resp.status_code == 404:
            why = _error_text(resp)
            if "not found" in why.lower():
                raise VlmUnavailable(
                    f"model {self.model!r} is not pulled on {self.base_url} ({why}); "
                    f"run `ollama pull {self.model}` there"
                )
            raise VlmError(
                f"{self.server} at {self.base_url} answered 404 ({why}); is this {self.server}?"
            )
        if resp.status_code != 200:
            raise VlmError(
                f"{self.server} at {self.base_url} answered HTTP {resp.status_code}: "
                f"{_error_text(resp)}"
            )
        try:
            body = resp.json()
        except ValueError:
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
            raise VlmError(f"Ollama at {self.base_url} sent a reply with no message.content")
        timing: dict[str, Any] = {k: body[k] for k in TIMING_FIELDS if isinstance(body.get(k), int)}
        if isinstance(body.get("done_reason"), str):
            timing["done_reason"] = body["done_reason"]
        if isinstance(msg, dict) and isinstance(msg.get("thinking"), str) and msg["thinking"]:
            timing["thinking_chars"] = len(msg["thinking"])
        model = body.get("model") if isinstance(body.get("model"), str) else self.model
        return VlmReply(
            text=content, model=str(model), timing=timing, queue_ms=server_queue_ms(timing)
        )

    def rejects_schema(self, resp: httpx.Response) -> bool:
        """The server refused the reply schema (this API's field for it), not the request."""
        return _rejects_schema(resp)

    def _post_chat(
        self,
        path: str,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None,
    ) -> httpx.Response:
        """POST a chat; a server that rejects the schema is asked again in plain JSON mode."""
        resp = self._send("POST", path, self.request_body(messages, images, options, schema))
        if schema is not None and self.schema_format and self.rejects_schema(resp):
            self.schema_format = False  # and for every later request
            resp = self._send("POST", path, self.request_body(messages, images, options))
        return resp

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
