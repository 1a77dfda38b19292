"""Turn `--vlm` into a backend: none, ollama://HOST:PORT/MODEL, openai://..., replay:FILE."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from sasctl.errors import UsageError, check_seconds, opt
from sasctl.vlm.limiter import LimitedBackend
from sasctl.vlm.ollama import DEFAULT_PORT, DEFAULT_TIMEOUT_S, OllamaBackend
from sasctl.vlm.openai import OpenAIBackend
from sasctl.vlm.replay import ReplayBackend
from sasctl.vlm.settings import VlmSettings

FORMS = "none, ollama://HOST:PORT/MODEL, openai://HOST:PORT/MODEL, replay:FILE"
OPENAI_DEFAULT_PORT = 8000  # vLLM's; llama.cpp uses 8080 and LM Studio 1234: give the port


@dataclass(frozen=True)
class VlmSetup:
    """A ready backend (behind the concurrency limit) and what the startup record says of it."""

    backend: LimitedBackend
    model: str
    provenance: dict[str, Any] = field(default_factory=dict)
    settings: VlmSettings = field(default_factory=VlmSettings)
    warnings: tuple[str, ...] = ()


def parse_ollama(spec: str, default_port: int = DEFAULT_PORT) -> tuple[str, str]:
    """`ollama://host[:port]/model` (or `openai://...`) -> (http://host:port, model)."""
    parts = urlsplit(spec)
    model = parts.path.lstrip("/")
    if not parts.hostname or not model:
        scheme = parts.scheme or "ollama"
        raise UsageError(
            f"{opt('vlm')} {spec!r}: expected {scheme}://HOST:PORT/MODEL, e.g. "
            f"{scheme}://localhost:{default_port}/qwen3.5:4b"
        )
    try:
        port = parts.port or default_port
    except ValueError:
        raise UsageError(f"{opt('vlm')} {spec!r}: the port is not a number") from None
    host = f"[{parts.hostname}]" if ":" in parts.hostname else parts.hostname
    return f"http://{host}:{port}", model


def open_vlm(
    spec: str,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    concurrency: int = 1,
    preflight: bool = True,
    settings: VlmSettings | None = None,
) -> VlmSetup | None:
    """The backend a `--vlm` value names (None for `none`); a server is checked before use."""
    settings = settings or VlmSettings()
    if concurrency < 1:
        raise UsageError(f"{opt('vlm_concurrency')} {concurrency}: must be at least 1")
    check_seconds(opt("vlm_timeout"), timeout_s)
    if spec.lower() == "none":
        return None
    for scheme, cls, port in (
        ("ollama://", OllamaBackend, DEFAULT_PORT),
        ("openai://", OpenAIBackend, OPENAI_DEFAULT_PORT),
    ):
        if spec.startswith(scheme):
            base, model = parse_ollama(spec, port)
            server = cls(
                base,
                model,
                timeout_s=timeout_s,
                think=settings.think,
                keep_alive=settings.keep_alive,
            )
            prov = server.preflight() if preflight else {"vlm_model": model}
            warning = server.vision_warning()
            return VlmSetup(
                LimitedBackend(server, concurrency),
                model,
                prov,
                settings,
                (warning,) if warning else (),
            )
    if spec.startswith("replay:"):
        path = Path(spec.removeprefix("replay:"))
        replay = ReplayBackend.from_file(path)
        return VlmSetup(
            LimitedBackend(replay, concurrency),
            replay.model,
            {"vlm_model": replay.model},
            settings,
        )
    raise UsageError(f"{opt('vlm')} {spec}: unknown VLM; accepted: {FORMS}")
