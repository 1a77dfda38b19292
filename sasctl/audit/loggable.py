"""Make any record writable: what JSON or the reader cannot hold is clamped or stringified.

A decision is logged after the robot has acted, so a value the serialiser refuses (an integer
beyond 64 bits from a model's `eval_count`, nesting deeper than orjson's limit, a lone UTF-16
surrogate, a non-string key) must never cost the record. `loggable` returns a copy holding
only what JSON and the frames can represent, and the JSON pointer of every value it changed;
the writer stores those pointers in the record's `_unrepresentable` field, so nothing changes
silently. Long text (a model's raw reply) is cut by `clip_text`, which keeps its size and MD5.
"""

from __future__ import annotations

import hashlib
import math
from typing import Any

INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1
# orjson refuses deeper nesting (255); no field the navigator writes comes near this.
MAX_DEPTH = 64
# A stringified value is cut here: the flag says it was changed, the prefix says what it was.
MAX_STRING_OF_VALUE = 200
# How much of a model's raw reply a record keeps (its full size and MD5 are logged too).
MAX_RAW_TEXT = 4096
# Any other string is cut here (and flagged): a 50 MB "reason" must not make a 50 MB line.
MAX_STRING = 65536


def _pointer(path: tuple[str, ...]) -> str:
    return "".join("/" + p.replace("~", "~0").replace("/", "~1") for p in path)


def _short(text: str) -> str:
    return text if len(text) <= MAX_STRING_OF_VALUE else text[:MAX_STRING_OF_VALUE] + "…"


def _int_text(v: int) -> str:
    # str() of an int over 4300 digits raises; its size is then what is worth keeping.
    bits = v.bit_length()
    return str(v) if bits < 14000 else f"<integer of {bits} bits>"


def _str(v: str) -> tuple[str, bool]:
    try:
        v.encode("utf-8")
    except UnicodeEncodeError:  # a lone surrogate: keep the text, escape the bad code points
        return v.encode("utf-8", "backslashreplace").decode("utf-8"), True
    return v, False


def loggable(value: Any) -> tuple[Any, list[str]]:
    """A JSON-safe copy of `value` and the pointers of everything that had to change."""
    changed: list[str] = []
    out = _clean(value, (), changed, 0)
    return out, changed


def _clean(v: Any, path: tuple[str, ...], changed: list[str], depth: int) -> Any:
    if v is None or isinstance(v, bool):
        return v
    if isinstance(v, int):
        if INT64_MIN <= v <= INT64_MAX:
            return v
        changed.append(_pointer(path))
        return _int_text(v)
    if isinstance(v, float):
        if math.isfinite(v):
            return v
        changed.append(_pointer(path))
        return None
    if isinstance(v, str):
        s, bad = _str(v[:MAX_STRING])
        if bad or len(v) > MAX_STRING:
            changed.append(_pointer(path))
        return s
    if depth >= MAX_DEPTH and isinstance(v, dict | list | tuple):
        changed.append(_pointer(path))  # (repr of what lies below could itself recurse)
        return f"<{type(v).__name__} nested deeper than {MAX_DEPTH} levels>"
    if isinstance(v, dict):
        out: dict[str, Any] = {}
        for k, x in v.items():
            key, bad = _str(k) if isinstance(k, str) else (_short(str(k)), True)
            if bad:
                changed.append(_pointer((*path, key)))
            out[key] = _clean(x, (*path, key), changed, depth + 1)
        return out
    if isinstance(v, list | tuple):
        return [_clean(x, (*path, str(i)), changed, depth + 1) for i, x in enumerate(v)]
    changed.append(_pointer(path))
    return _short(str(v))


def clip_text(field: str, text: str | None, limit: int = MAX_RAW_TEXT) -> dict[str, Any]:
    """`{field: text}`, or its first `limit` characters plus `field_chars` and `field_md5`."""
    if text is None or len(text) <= limit:
        return {field: text}
    blob = text.encode("utf-8", "backslashreplace")
    return {
        field: text[:limit],
        f"{field}_chars": len(text),
        f"{field}_md5": hashlib.md5(blob).hexdigest(),
        f"{field}_truncated": True,
    }
