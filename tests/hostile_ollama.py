"""A loopback Ollama that misbehaves on /api/chat: slow, stalled, trickling, endless, huge, deep.

It answers /api/version, /api/show and /api/tags like Ollama (so `--vlm` preflight passes) and
serves /api/chat according to `mode`, writing raw bytes to the socket so that a test controls
exactly how (and how slowly) a reply arrives. Bound to 127.0.0.1 on a free port.
"""

from __future__ import annotations

import json
import socket
import socketserver
import threading
import time
from typing import Any

MODEL = "qwen3.5:4b"
STOP_AFTER_S = 30.0  # every misbehaviour ends by itself, so no test can hang on the server

MODES = (
    "slow_body",  # headers at once, then the body one byte a second
    "slow_headers",  # the status line and headers one byte a second
    "stalled",  # reads the request, sends nothing
    "endless",  # chunked transfer, a chunk every 0.05 s, forever
    "huge",  # a 20 MB body
    "big_reply",  # a valid reply whose content is 2 MB of prose
    "deep_body",  # the HTTP body nested 100,000 arrays deep
    "deep_content",  # a valid body whose message.content is 100,000 `[`
    "malformed",  # a body that is not JSON
    "eval_count",  # a valid reply with eval_count 10^30
    "ok",  # a valid reply naming node 9
)


def _reply(content: str, **extra: Any) -> bytes:
    body = {"model": MODEL, "message": {"role": "assistant", "content": content},
            "done": True, "total_duration": 1_000_000, "eval_count": 10, **extra}  # fmt: skip
    return json.dumps(body).encode()


def _head(length: int | None, chunked: bool = False) -> bytes:
    lines = ["HTTP/1.1 200 OK", "Content-Type: application/json"]
    lines.append("Transfer-Encoding: chunked" if chunked else f"Content-Length: {length}")
    return ("\r\n".join(lines) + "\r\n\r\n").encode()


class _Handler(socketserver.BaseRequestHandler):
    server: _Server

    def handle(self) -> None:
        sock: socket.socket = self.request
        sock.settimeout(STOP_AFTER_S)
        try:
            path, _ = self._read_request(sock)
            if path in ("/api/version", "/api/show", "/api/tags"):
                body = {
                    "/api/version": {"version": "0.30.2"},
                    "/api/show": {"details": {"quantization_level": "Q4_K_M"}},
                    "/api/tags": {"models": [{"name": MODEL, "digest": "0" * 64}]},
                }[path]
                data = json.dumps(body).encode()
                sock.sendall(_head(len(data)) + data)
                return
            self.server.chats += 1
            self._chat(sock, self.server.mode)
        except OSError:
            return  # the client gave up (its deadline): that is the point

    def _read_request(self, sock: socket.socket) -> tuple[str, bytes]:
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = sock.recv(65536)
            if not chunk:
                raise OSError("closed")
            data += chunk
        head, body = data.split(b"\r\n\r\n", 1)
        lines = head.decode("latin-1").split("\r\n")
        length = next(
            (int(h.split(":", 1)[1]) for h in lines if h.lower().startswith("content-length")), 0
        )
        while len(body) < length:
            chunk = sock.recv(65536)
            if not chunk:
                break
            body += chunk
        return lines[0].split()[1], body

    def _chat(self, sock: socket.socket, mode: str) -> None:
        end = time.monotonic() + STOP_AFTER_S
        ok = _reply('{"node_id": 9, "reason": "radiator"}')
        if mode == "ok":
            sock.sendall(_head(len(ok)) + ok)
        elif mode in ("slow_body", "slow_headers"):
            data = _head(len(ok)) + ok
            if mode == "slow_body":
                sock.sendall(_head(len(ok)))
                data = ok
            for b in data:
                if time.monotonic() > end:
                    return
                sock.sendall(bytes([b]))
                time.sleep(1.0)
        elif mode == "stalled":
            time.sleep(STOP_AFTER_S)
        elif mode == "endless":
            sock.sendall(_head(None, chunked=True))
            while time.monotonic() < end:
                sock.sendall(b"1\r\n \r\n")
                time.sleep(0.05)
        elif mode == "huge":
            size = 20 << 20
            sock.sendall(_head(size))
            block = b" " * 65536
            for _ in range(size // len(block)):
                sock.sendall(block)
        else:
            data = {
                "big_reply": _reply("I think " * 250_000 + '{"node_id": 9}'),
                "deep_body": b"[" * 100_000 + b"]" * 100_000,
                "deep_content": _reply("[" * 100_000),
                "malformed": b"{this is not json",
                "eval_count": _reply('{"node_id": 9, "reason": "r"}', eval_count=10**30),
            }[mode]
            sock.sendall(_head(len(data)) + data)


class _Server(socketserver.ThreadingTCPServer):
    daemon_threads = True
    allow_reuse_address = True
    mode = "ok"
    chats = 0


class HostileOllama:
    """Context manager: `with HostileOllama("stalled") as h: ... h.spec ...`."""

    def __init__(self, mode: str) -> None:
        assert mode in MODES, mode
        self._server = _Server(("127.0.0.1", 0), _Handler)
        self._server.mode = mode
        self.port = self._server.server_address[1]
        self.url = f"http://127.0.0.1:{self.port}"
        self.spec = f"ollama://127.0.0.1:{self.port}/{MODEL}"

    @property
    def chats(self) -> int:
        """How many /api/chat requests arrived."""
        return self._server.chats

    def __enter__(self) -> HostileOllama:
        threading.Thread(target=self._server.serve_forever, daemon=True).start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.shutdown()
        self._server.server_close()
