"""`sasctl run --listen HOST:PORT`: the mission endpoint (the paper's L4) in front of the loop.

A small Starlette app served by uvicorn on a background thread; the navigator loop stays on
the main thread (so Ctrl-C and SIGTERM behave as in every `sasctl run`) and takes its
instructions from the `MissionBook` instead of a file:

- `POST /missions` `{"instruction": "..."}` → 202 `{"id", "status", "ahead"}` (503 when the
  queue is full or the run is stopping);
- `GET /missions/{id}` → the mission, with its decision record once it is done;
- `GET /decisions/stream` → server-sent events, one `decision` event per logged decision;
- `GET /health` → session, log, queue.

Bound to a loopback address the endpoint is open; bound to anything else it needs a bearer token
(`--token` / `SASCTL_TOKEN`), and with a token every request must carry
`Authorization: Bearer TOKEN`. Request bodies are limited to `MAX_BODY_BYTES`, instructions to
`MAX_INSTRUCTION_CHARS`. Everything is logged to the same audit log as any run.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import socket
import threading
from collections.abc import AsyncIterator, Awaitable, Callable
from dataclasses import dataclass
from typing import Any

import orjson

from sasctl.audit.record import Decision
from sasctl.errors import UsageError, opt
from sasctl.missions.book import Closed, MissionBook, QueueFull
from sasctl.navigate.interrupts import Interrupts
from sasctl.navigate.navigator import Navigator, Progress
from sasctl.navigate.session import RunOptions, RunSummary, run_session

MAX_BODY_BYTES = 16 * 1024
MAX_INSTRUCTION_CHARS = 1000
KEEPALIVE_S = 15.0
LOOPBACK_NAMES = frozenset({"localhost"})


@dataclass(frozen=True, slots=True)
class Listen:
    """Where to listen and who may talk to us."""

    host: str
    port: int
    token: str | None = None
    max_queued: int = 16

    @property
    def loopback(self) -> bool:
        """True for 127.0.0.0/8, ::1 and localhost."""
        return is_loopback(self.host)


def is_loopback(host: str) -> bool:
    """True when `host` can only be reached from this machine."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def parse_listen(text: str, token: str | None, max_queued: int = 16) -> Listen:
    """`HOST:PORT` (`[::1]:PORT` for IPv6) checked; beyond loopback a token is required."""
    host, sep, port_text = text.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not sep or not host or not port_text.isdigit() or int(port_text) > 65535:
        raise UsageError(f"{opt('listen')} {text!r}: expected HOST:PORT, e.g. 127.0.0.1:8765")
    if max_queued < 1:
        raise UsageError(f"{opt('queue_size')} {max_queued}: must be at least 1")
    listen = Listen(host, int(port_text), token or None, max_queued)
    if not listen.loopback and listen.token is None:
        raise UsageError(
            f"{opt('listen')} {text}: reachable beyond this machine; give a bearer token with "
            f"{opt('token')} or SASCTL_TOKEN (or listen on 127.0.0.1)"
        )
    return listen


def bind(listen: Listen) -> socket.socket:
    """The listening socket, bound now so that a taken port fails before any log is written."""
    family = socket.AF_INET6 if ":" in listen.host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((listen.host, listen.port))
    except OSError as exc:
        sock.close()
        raise UsageError(
            f"{opt('listen')} {listen.host}:{listen.port}: cannot bind ({exc.strerror})"
        ) from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def url_of(sock: socket.socket) -> str:
    """http://HOST:PORT of a bound socket (the real port when 0 was asked for)."""
    host, port = sock.getsockname()[:2]
    return f"http://[{host}]:{port}" if ":" in host else f"http://{host}:{port}"


def create_app(book: MissionBook, token: str | None, info: Callable[[], dict[str, Any]]) -> Any:
    """The Starlette app over a mission book (`info` adds session facts to /health)."""
    from starlette.applications import Starlette
    from starlette.requests import Request
    from starlette.responses import JSONResponse, Response, StreamingResponse
    from starlette.routing import Route

    def error(status: int, message: str, **headers: str) -> Response:
        return JSONResponse({"error": message}, status_code=status, headers=headers or None)

    def guarded(
        handler: Callable[[Request], Awaitable[Response]],
    ) -> Callable[[Request], Awaitable[Response]]:
        async def check(request: Request) -> Response:
            if token is not None:
                given = request.headers.get("authorization", "")
                scheme, _, value = given.partition(" ")
                ok = scheme.lower() == "bearer" and hmac.compare_digest(
                    value.strip().encode(), token.encode()
                )
                if not ok:
                    return error(401, "bearer token required", **{"WWW-Authenticate": "Bearer"})
            return await handler(request)

        return check

    async def health(request: Request) -> Response:
        return JSONResponse({"status": "ok", **info(), **book.status()})

    async def submit(request: Request) -> Response:
        declared = request.headers.get("content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > MAX_BODY_BYTES):
            return error(413, f"request body over {MAX_BODY_BYTES} bytes")
        body = bytearray()
        async for chunk in request.stream():
            body += chunk
            if len(body) > MAX_BODY_BYTES:
                return error(413, f"request body over {MAX_BODY_BYTES} bytes")
        try:
            doc = orjson.loads(bytes(body))
        except orjson.JSONDecodeError:
            return error(400, 'expected a JSON object {"instruction": "..."}')
        instruction = doc.get("instruction") if isinstance(doc, dict) else None
        if not isinstance(instruction, str) or not instruction.strip():
            return error(400, "instruction: a non-empty string is required")
        instruction = instruction.strip()
        if len(instruction) > MAX_INSTRUCTION_CHARS:
            return error(413, f"instruction: over {MAX_INSTRUCTION_CHARS} characters")
        if any(c in instruction for c in "\r\n\x00"):
            return error(400, "instruction: one line, no control characters")
        try:
            mission, ahead = book.submit(instruction)
        except QueueFull:
            return error(503, f"queue full ({book.max_queued} missions)", **{"Retry-After": "5"})
        except Closed:
            return error(503, "the run is stopping; no new missions")
        body_out = {"id": mission.id, "status": mission.status, "ahead": ahead}
        return JSONResponse(body_out, status_code=202,
                            headers={"Location": f"/missions/{mission.id}"})  # fmt: skip

    async def mission(request: Request) -> Response:
        found = book.get(request.path_params["mission_id"])
        if found is None:
            return error(404, "no such mission")
        return JSONResponse(found)

    async def stream(request: Request) -> Response:
        q = book.subscribe()

        async def events() -> AsyncIterator[bytes]:
            try:
                yield b": sasctl decision stream\n\n"
                while True:
                    try:
                        event = await asyncio.wait_for(q.get(), KEEPALIVE_S)
                    except TimeoutError:
                        yield b": keep-alive\n\n"
                        continue
                    if event is None:
                        return
                    data = orjson.dumps(event, option=orjson.OPT_SORT_KEYS)
                    head = f"event: decision\nid: {event['mission'] or ''}\n".encode()
                    yield head + b"data: " + data + b"\n\n"
            finally:
                book.unsubscribe(q)

        return StreamingResponse(
            events(),
            media_type="text/event-stream",
            headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
        )

    routes = [
        Route("/health", guarded(health), methods=["GET"]),
        Route("/missions", guarded(submit), methods=["POST"]),
        Route("/missions/{mission_id}", guarded(mission), methods=["GET"]),
        Route("/decisions/stream", guarded(stream), methods=["GET"]),
    ]
    return Starlette(routes=routes)


class Server:
    """uvicorn on a background thread, over an already bound socket."""

    def __init__(self, app: Any, sock: socket.socket) -> None:
        import uvicorn

        config = uvicorn.Config(
            app,
            log_level="warning",
            access_log=False,
            lifespan="off",
            limit_concurrency=64,
            timeout_keep_alive=5,
            timeout_graceful_shutdown=2,
            h11_max_incomplete_event_size=MAX_BODY_BYTES,
        )
        self._server = uvicorn.Server(config)
        self._sock = sock
        self._thread = threading.Thread(target=self._run, name="sasctl-listen", daemon=True)

    def _run(self) -> None:
        # Off the main thread uvicorn installs no signal handlers: Ctrl-C stays the loop's.
        self._server.run(sockets=[self._sock])

    def start(self) -> None:
        """Serve until `stop()`."""
        self._thread.start()

    def stop(self) -> None:
        """Finish open requests (2 s at most) and stop serving."""
        self._server.should_exit = True
        self._thread.join(10.0)
        self._sock.close()


class _Both:
    """The terminal status line and the mission book, both told of every decision."""

    def __init__(self, status: Progress | None, book: MissionBook) -> None:
        self.status = status
        self.book = book

    def stage(self, instruction: str, stage: str) -> None:
        if self.status is not None:
            self.status.stage(instruction, stage)

    def decided(self, decision: Decision) -> None:
        self.book.decided(decision)
        if self.status is not None:
            self.status.decided(decision)


def serve_missions(
    opts: RunOptions,
    listen: Listen,
    *,
    progress: Progress | None = None,
    notify: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> RunSummary:
    """`run_session` with the mission endpoint as its instruction source; returns at Ctrl-C.

    `stop` (tests, embedding) ends the run like a Ctrl-C between missions.
    """
    sock = bind(listen)
    interrupts = Interrupts(notify)

    def should_stop() -> bool:
        if stop is not None and stop.is_set():
            interrupts.request_stop("stopped")
        return interrupts.stop_requested

    book = MissionBook(listen.max_queued, should_stop)
    facts: dict[str, Any] = {"platform_id": opts.platform_id}
    server: Server | None = None

    def started(nav: Navigator) -> None:
        nonlocal server
        facts.update(session_id=nav.writer.session_id, log=str(nav.writer.path))
        server = Server(create_app(book, listen.token, lambda: dict(facts)), sock)
        server.start()
        if notify is not None:
            auth = "bearer token required" if listen.token else "loopback only, no token"
            notify(f"listening on {url_of(sock)} ({auth}); POST /missions, Ctrl-C to stop")

    try:
        return run_session(
            opts,
            book.instructions(),
            progress=_Both(progress, book),
            notify=notify,
            interrupts=interrupts,
            started=started,
        )
    finally:
        book.close()
        if server is not None:
            server.stop()
        else:
            sock.close()
