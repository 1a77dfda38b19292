"""Turn a `--vlm` option into a backend: `none`, `ollama://host:port/model`, `replay:FILE`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from sasctl.errors import UsageError
from sasctl.vlm.limiter import LimitedBackend
from sasctl.vlm.ollama import DEFAULT_PORT, DEFAULT_TIMEOUT_S, OllamaBackend
from sasctl.vlm.replay import ReplayBackend

FORMS = "none, ollama://HOST:PORT/MODEL, replay:FILE"


@dataclass(frozen=True)
class VlmSetup:
    """A ready backend (behind the concurrency limit) and what the startup record says of it."""

    backend: LimitedBackend
    model: str
    provenance: dict[str, Any] = field(default_factory=dict)


def parse_ollama(spec: str) -> tuple[str, str]:
    """`ollama://host[:port]/model` -> (http://host:port, model)."""
    parts = urlsplit(spec)
    model = parts.path.lstrip("/")
    if not parts.hostname or not model:
        raise UsageError(
            f"--vlm {spec!r}: expected ollama://HOST:PORT/MODEL, e.g. "
            "ollama://localhost:11434/qwen3.5:4b"
        )
    try:
        port = parts.port or DEFAULT_PORT
    except ValueError:
        raise UsageError(f"--vlm {spec!r}: the port is not a number") from None
    host = f"[{parts.hostname}]" if ":" in parts.hostname else parts.hostname
    return f"http://{host}:{port}", model


def open_vlm(
    spec: str,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    concurrency: int = 1,
    preflight: bool = True,
) -> VlmSetup | None:
    """The backend a `--vlm` value names (None for `none`); Ollama is checked before use."""
    if concurrency < 1:
        raise UsageError(f"--vlm-concurrency {concurrency}: must be at least 1")
    if timeout_s <= 0:
        raise UsageError(f"--vlm-timeout {timeout_s:g}: must be a positive number of seconds")
    if spec.lower() == "none":
        return None
    if spec.startswith("ollama://"):
        base, model = parse_ollama(spec)
        ollama = OllamaBackend(base, model, timeout_s=timeout_s)
        prov = ollama.preflight() if preflight else {"vlm_model": model}
        return VlmSetup(LimitedBackend(ollama, concurrency), model, prov)
    if spec.startswith("replay:"):
        path = Path(spec.removeprefix("replay:"))
        replay = ReplayBackend.from_file(path)
        return VlmSetup(
            LimitedBackend(replay, concurrency), replay.model, {"vlm_model": replay.model}
        )
    raise UsageError(f"--vlm {spec}: unknown VLM; accepted: {FORMS}")
