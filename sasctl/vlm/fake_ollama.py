"""A loopback Ollama for tests and demos, shipped like httpx's MockTransport.

It speaks Ollama's real wire format (`/api/chat`, `/api/show`, `/api/tags`, `/api/version`,
404 `{"error": "model ... not found"}` for a model that is not pulled) and the OpenAI-compatible
one (`/v1/models`, `/v1/chat/completions`, as vLLM, llama.cpp and LM Studio serve it); it can
play an old server that rejects a JSON Schema as `format`/`response_format`
(`reject_schema`) or a text-only model (`capabilities`). It answers from a `Script`,
serialises inference like Ollama does for one loaded model (`parallel` slots), and
reports `total_duration` the way Ollama does: including the time a request waited for a slot.
Every request is recorded, so a test can count what the real client sent.
"""

from __future__ import annotations

import hashlib
import json
import sys
import threading
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from sasctl.vlm.prompt import confirm_node_of, instruction_of
from sasctl.vlm.replay import describe_prompt, prompt_text
from sasctl.vlm.script import Script, kind_of

HOLD_TIMEOUT_S = 30.0  # a held request is released anyway after this, so no test can hang
CHAT_PATHS = ("/api/chat", "/v1/chat/completions")


def openai_reply(reply: dict[str, Any]) -> dict[str, Any]:
    """An Ollama /api/chat reply in the OpenAI chat-completions shape (token counts only)."""
    return {
        "id": "chatcmpl-fake",
        "object": "chat.completion",
        "model": reply["model"],
        "choices": [
            {"index": 0, "message": reply["message"], "finish_reason": reply["done_reason"]}
        ],
        "usage": {
            "prompt_tokens": reply["prompt_eval_count"],
            "completion_tokens": reply["eval_count"],
            "total_tokens": reply["prompt_eval_count"] + reply["eval_count"],
        },
    }


@dataclass
class Seen:
    """One request as the server saw it."""

    method: str
    path: str
    body: dict[str, Any] | None
    status: int = 200
    kind: str = "other"  # decision | confirm | other (chat requests only)
    instruction: str | None = None
    confirm_node: int | None = None
    queue_ms: float = 0.0
    arrived: float = field(default_factory=time.monotonic)


def _now_iso() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def _tokens(text: str) -> int:
    # Ollama counts model tokens; four characters a token is the usual rough equivalent.
    return max(1, len(text) // 4)


class _QuietServer(ThreadingHTTPServer):
    """A client that hangs up (a timed-out or cancelled call) is normal here, not a traceback."""

    def handle_error(self, request: Any, client_address: Any) -> None:
        if isinstance(sys.exc_info()[1], ConnectionError):
            return
        super().handle_error(request, client_address)


class FakeOllama:
    """A scripted Ollama on 127.0.0.1; use as a context manager or start()/stop()."""

    def __init__(
        self,
        script: Script,
        models: tuple[str, ...] = ("qwen3.5:4b",),
        *,
        parallel: int = 1,
        host: str = "127.0.0.1",
        port: int = 0,
        version: str = "0.12.3-fake",
        default_delay_s: float = 0.0,
        capabilities: tuple[str, ...] = ("completion", "vision"),
        reject_schema: bool = False,
    ) -> None:
        self.script = script
        self.capabilities = capabilities
        self.reject_schema = reject_schema
        self.default_delay_s = default_delay_s  # inference time of entries that set none
        self.models = models
        self.version = version
        self.seen: list[Seen] = []
        self._slots = threading.Semaphore(parallel)
        self._lock = threading.Lock()
        self._arrivals = threading.Condition(self._lock)
        self._chat_arrivals = 0
        self._in_flight = 0
        self.max_in_flight = 0
        self._server = _QuietServer((host, port), self._handler())
        self._server.daemon_threads = True
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        """http://127.0.0.1:PORT"""
        host, port = self._server.server_address[:2]
        return f"http://{host!s}:{port}"

    def spec(self, model: str | None = None, scheme: str = "ollama") -> str:
        """The `--vlm` option value that points `sasctl run` at this server."""
        return f"{scheme}://{self.url.removeprefix('http://')}/{model or self.models[0]}"

    def start(self) -> FakeOllama:
        """Serve in a background thread."""
        self._thread = threading.Thread(
            target=self._server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving and release the port."""
        self._server.shutdown()
        self._server.server_close()
        if self._thread is not None:
            self._thread.join()

    def __enter__(self) -> FakeOllama:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def count(self, path: str = "/api/chat", kind: str | None = None) -> int:
        """How many requests reached `path` (optionally only chat requests of one kind)."""
        with self._lock:
            return sum(1 for s in self.seen if s.path == path and kind in (None, s.kind))

    def chats(self) -> list[Seen]:
        """The chat requests (either wire format) so far, in arrival order."""
        with self._lock:
            return [s for s in self.seen if s.path in CHAT_PATHS]

    # -- request handling ------------------------------------------------------------------

    def _record(self, seen: Seen) -> None:
        with self._lock:
            self.seen.append(seen)

    def _model_info(self, name: str) -> dict[str, Any]:
        return {
            "name": name,
            "model": name,
            "modified_at": "2026-04-20T00:00:00Z",
            "size": 3_400_000_000,
            "digest": hashlib.sha256(name.encode()).hexdigest(),
            "details": {
                "format": "gguf",
                "family": "fake",
                "parameter_size": "4B",
                "quantization_level": "Q4_K_M",
            },
        }

    def _not_found(self, name: object, chat: bool) -> tuple[int, dict[str, Any]]:
        tail = ", try pulling it first" if chat else ""
        return 404, {"error": f'model "{name}" not found{tail}'}

    def handle(self, method: str, path: str, body: dict[str, Any] | None) -> tuple[int, Any]:
        """Answer one request: (status, JSON body or list of NDJSON chunks)."""
        seen = Seen(method, path, body)
        self._record(seen)  # on arrival, so a request that never completes is still counted
        status, answer = self._route(seen)
        seen.status = status
        return status, answer

    def _route(self, seen: Seen) -> tuple[int, Any]:
        body = seen.body or {}
        if seen.path == "/api/version" and seen.method == "GET":
            return 200, {"version": self.version}
        if seen.path == "/api/tags" and seen.method == "GET":
            return 200, {"models": [self._model_info(m) for m in self.models]}
        if seen.path == "/api/show" and seen.method == "POST":
            name = body.get("model") or body.get("name")
            if name not in self.models:
                return self._not_found(name, chat=False)
            info = self._model_info(str(name))
            caps = list(self.capabilities)
            return 200, {"details": info["details"], "model_info": {}, "capabilities": caps}
        if seen.path == "/api/chat" and seen.method == "POST":
            if self.reject_schema and not isinstance(body.get("format", ""), str):
                # What Ollama before 0.5 answers when `format` is not a string.
                return 400, {
                    "error": "json: cannot unmarshal object into Go struct field "
                    "ChatRequest.format of type string"
                }
            return self._chat(seen, body)
        if seen.path == "/v1/models" and seen.method == "GET":
            return 200, {
                "object": "list",
                "data": [{"id": m, "object": "model"} for m in self.models],
            }
        if seen.path == "/v1/chat/completions" and seen.method == "POST":
            fmt = body.get("response_format")
            if self.reject_schema and isinstance(fmt, dict) and fmt.get("type") == "json_schema":
                return 400, {"error": {"message": "response_format type json_schema unsupported"}}
            status, reply = self._chat(seen, body)
            return status, openai_reply(reply) if status == 200 else reply
        return 404, {"error": "404 page not found"}

    def _chat(self, seen: Seen, body: dict[str, Any]) -> tuple[int, Any]:
        model = body.get("model")
        if not isinstance(model, str) or not model:
            return 400, {"error": "model is required"}
        if model not in self.models:
            return self._not_found(model, chat=True)
        messages = body.get("messages")
        if not isinstance(messages, list):
            return 400, {"error": "messages must be a list"}
        prompt = prompt_text(messages)
        seen.kind = kind_of(prompt)
        seen.instruction = instruction_of(prompt)
        seen.confirm_node = confirm_node_of(prompt)
        entry = self.script.answer(prompt)
        # Ollama's total_duration runs from the request's arrival, so a held request (waiting
        # for its partner, as a queued one waits for a slot) counts that wait as server queueing:
        # otherwise the hold would show up in the client's inference time (`vlm_ms`).
        arrived = time.monotonic()
        with self._arrivals:
            self._chat_arrivals += 1
            self._arrivals.notify_all()
            if entry is not None and entry.hold_until:
                self._arrivals.wait_for(
                    lambda: self._chat_arrivals >= entry.hold_until, timeout=HOLD_TIMEOUT_S
                )
        if entry is None:
            return 500, {"error": f"fake ollama: no scripted reply for {describe_prompt(prompt)}"}
        with self._slots:
            started = time.monotonic()
            with self._lock:
                self._in_flight += 1
                self.max_in_flight = max(self.max_in_flight, self._in_flight)
            time.sleep(entry.delay_s or self.default_delay_s)
            with self._lock:
                self._in_flight -= 1
        finished = time.monotonic()
        seen.queue_ms = (started - arrived) * 1000
        if entry.status != 200:
            return entry.status, {"error": entry.error or "scripted error"}
        service_ns = int((finished - started) * 1e9)
        reply = {
            "model": model,
            "created_at": _now_iso(),
            "message": {"role": "assistant", "content": entry.reply},
            "done": True,
            "done_reason": "stop",
            "total_duration": int((finished - arrived) * 1e9),
            "load_duration": 0,
            "prompt_eval_count": _tokens(prompt),
            "prompt_eval_duration": service_ns * 2 // 5,
            "eval_count": _tokens(entry.reply),
            "eval_duration": service_ns - service_ns * 2 // 5,
        }
        if body.get("stream", seen.path == "/api/chat") is not False:
            first = {k: reply[k] for k in ("model", "created_at", "message")} | {"done": False}
            last = reply | {"message": {"role": "assistant", "content": ""}}
            return 200, [first, last]
        return 200, reply

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        fake = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"
            # Headers and body go out in two writes; without this, Nagle plus delayed ACK
            # adds ~40 ms to every loopback reply and would masquerade as inference time.
            disable_nagle_algorithm = True

            def log_message(self, format: str, *args: Any) -> None:
                return  # quiet: tests read fake.seen instead

            def _serve(self, method: str) -> None:
                length = int(self.headers.get("Content-Length") or 0)
                raw = self.rfile.read(length) if length else b""
                body: dict[str, Any] | None = None
                if raw:
                    try:
                        parsed = json.loads(raw)
                    except json.JSONDecodeError:
                        self._send(400, {"error": "invalid character in request body"})
                        return
                    body = parsed if isinstance(parsed, dict) else None
                status, answer = fake.handle(method, self.path, body)
                self._send(status, answer)

            def _send(self, status: int, answer: Any) -> None:
                if isinstance(answer, list):
                    data = b"".join(json.dumps(c).encode() + b"\n" for c in answer)
                    ctype = "application/x-ndjson"
                else:
                    data = json.dumps(answer).encode()
                    ctype = "application/json; charset=utf-8"
                self.send_response(status)
                self.send_header("Content-Type", ctype)
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def do_GET(self) -> None:
                self._serve("GET")

            def do_POST(self) -> None:
                self._serve("POST")

        return Handler


def serve(
    script: Path,
    *,
    port: int = 0,
    models: tuple[str, ...] = ("qwen3.5:4b",),
    parallel: int = 1,
    delay_s: float = 0.0,
) -> None:
    """Run a fake Ollama in the foreground until interrupted (for demos and manual tests)."""
    fake = FakeOllama(
        Script.load(script), models, parallel=parallel, port=port, default_delay_s=delay_s
    ).start()
    sys.stdout.write(f"fake ollama on {fake.url}: use --vlm {fake.spec()}\n")
    sys.stdout.flush()
    try:
        while True:
            time.sleep(3600)
    finally:
        fake.stop()
        sys.stderr.write(f"fake ollama: served {fake.count()} chat requests\n")
