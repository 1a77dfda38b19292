"""`--vlm-option KEY=VALUE`: the model options and request settings a user may change.

Model options (`temperature`, `seed`, `num_ctx`, `num_predict`) go in Ollama's `options`
(and become `temperature`, `seed`, `max_tokens` for an OpenAI-compatible server); `think` and
`keep_alive` are request fields. Everything else is refused by name, so a typo is not silently
sent to the server and ignored there.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from sasctl.errors import UsageError, opt
from sasctl.vlm.ask import OPTIONS

# Ollama unloads an idle model after 5 min by default; escalations are rare (a few per hour),
# so each would pay a multi-second reload. Keep the model loaded for a working day.
DEFAULT_KEEP_ALIVE = "8h"
THINK_LEVELS = ("low", "medium", "high")  # gpt-oss style levels, besides true/false


def _int(key: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise UsageError(f"{opt('vlm_options')} {key}={text}: expected an integer") from None


def _float(key: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise UsageError(f"{opt('vlm_options')} {key}={text}: expected a number") from None


def _think(key: str, text: str) -> bool | str:
    low = text.strip().lower()
    if low in ("true", "yes", "on", "1"):
        return True
    if low in ("false", "no", "off", "0"):
        return False
    if low in THINK_LEVELS:
        return low
    raise UsageError(
        f"{opt('vlm_options')} {key}={text}: expected true, false or {'/'.join(THINK_LEVELS)}"
    )


def _keep_alive(key: str, text: str) -> str | int:
    t = text.strip()
    if not t:
        raise UsageError(
            f"{opt('vlm_options')} {key}=: give a duration such as 30m, 8h or -1 (forever)"
        )
    try:
        return int(t)  # seconds; -1 keeps the model loaded forever
    except ValueError:
        return t  # a Go duration string ("30m", "8h"): the server checks it


MODEL_OPTIONS = {"temperature": _float, "seed": _int, "num_ctx": _int, "num_predict": _int}
REQUEST_FIELDS = ("think", "keep_alive")
KEYS = (*MODEL_OPTIONS, *REQUEST_FIELDS)


@dataclass(frozen=True, slots=True)
class VlmSettings:
    """Model options (§4.3 defaults, overridden by the user), thinking and keep-alive."""

    options: Mapping[str, Any] = field(default_factory=lambda: dict(OPTIONS))
    think: bool | str = False
    keep_alive: str | int = DEFAULT_KEEP_ALIVE


def parse_vlm_options(pairs: Iterable[str]) -> VlmSettings:
    """`["temperature=0", "think=true"]` -> VlmSettings; a bad pair is a usage error."""
    options = dict(OPTIONS)
    think: bool | str = False
    keep_alive: str | int = DEFAULT_KEEP_ALIVE
    for pair in pairs:
        key, sep, value = pair.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(
                f"{opt('vlm_options')} {pair!r}: expected KEY=VALUE ({', '.join(KEYS)})"
            )
        if key in MODEL_OPTIONS:
            options[key] = MODEL_OPTIONS[key](key, value)
        elif key == "think":
            think = _think(key, value)
        elif key == "keep_alive":
            keep_alive = _keep_alive(key, value)
        else:
            raise UsageError(
                f"{opt('vlm_options')} {key}: unknown option; accepted: {', '.join(KEYS)}"
            )
    return VlmSettings(options, think, keep_alive)
