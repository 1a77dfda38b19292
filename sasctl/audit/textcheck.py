"""The fast check: a line's JSON text validated by jsonschema-rs, no Python object built.

orjson's parse alone costs about as much per record as jsonschema-rs parsing *and* validating
the bytes, because it builds a hundred Python objects a decision. So `validate` asks this check
first, and it only ever vouches: a line it accepts is one the reference path (orjson, then the
compiled validator of `schema.py`) accepts too, and a line it cannot vouch for goes that path,
which says why, in the messages it always gave. Where the two could disagree it steps aside:

- a number beyond a double (``1e400``): jsonschema-rs reads numbers exactly, orjson refuses the
  line. Such a number has an exponent of three digits or a run of 200 digits (199 before an
  exponent of at most 99 stay finite); a file whose text holds neither needs no test per line,
  and in one that does, each line that may is left to the reference path;
- anything before the ``{`` (a byte-order mark orjson refuses, whitespace): only lines that
  start with ``{`` are checked;
- a ``$`` in a patternProperties key: fastjsonschema reads it as Python does (a last newline
  may follow), so the check's copy of the schema says so (``\\n?$``; `_for_engine`).

Everything else on which they could differ makes jsonschema-rs the stricter one, which costs
only speed: nesting beyond 128 levels, decimals beyond a double's precision (exact comparison
with bounds that are doubles can only reject more), a ``$`` in `pattern` (end of text in both:
fastjsonschema writes it as ``\\Z``). `tests/test_audit_textcheck.py` holds the two to the
same verdicts over every fixture line, the schema's method variants and mutated records.
"""

from __future__ import annotations

import re
from functools import cache
from typing import Any

import jsonschema_rs

from sasctl.audit.numbers import may_overflow
from sasctl.audit.schema import audit_schema

_TYPE = re.compile(rb'"_type"\s*:\s*"([A-Za-z_]{1,64})"')


_END = r"(?![\s\S])"  # end of text, which Python's `$` is not: that also matches before a last \n


def _for_engine(node: Any) -> Any:
    """`node` with its patterns as the reference validator reads them, spelled for jsonschema-rs.

    A patternProperties key's final `$` becomes `\\n?$`: fastjsonschema rewrites `$` as `\\Z`
    in `pattern` only, so for it `{"a_bytes\\n": "s"}` breaks `images`; any other `$` in a key
    is refused. A `pattern` ending in `(?![\\s\\S])` ends in `$` instead, the same (no multiline
    flag) without the backtracking engine's lookahead: about a quarter of the check's time.
    """
    if isinstance(node, list):
        return [_for_engine(v) for v in node]
    if not isinstance(node, dict):
        return node
    out = {k: _for_engine(v) for k, v in node.items()}
    pattern = out.get("pattern")
    if (
        isinstance(pattern, str)
        and pattern.endswith(_END)
        and not _escaped(pattern, len(pattern) - len(_END))
    ):
        out["pattern"] = pattern[: -len(_END)] + "$"
    props = out.get("patternProperties")
    if isinstance(props, dict):
        renamed = {}
        for key, sub in props.items():
            body = key[:-1] if key.endswith("$") and not _escaped(key, len(key) - 1) else key
            if "$" in body:
                raise ValueError(f"patternProperties key {key!r}: only a final `$` is mirrored")
            renamed[body + "\\n?$" if body != key else key] = sub
        out["patternProperties"] = renamed
    return out


def _escaped(text: str, at: int) -> bool:
    slashes = len(text[:at]) - len(text[:at].rstrip("\\"))
    return slashes % 2 == 1


@cache
def _validators() -> dict[str, jsonschema_rs.JsonTextValidator]:
    """Per record type, the whole schema with `_type` narrowed to that type: a line one of
    them accepts is valid under the schema and of that type, read from its own parse."""
    schema = _for_engine(audit_schema())
    out: dict[str, jsonschema_rs.JsonTextValidator] = {}
    for kind in schema["properties"]["_type"]["enum"]:
        narrowed: dict[str, Any] = {**schema["properties"], "_type": {"const": kind}}
        out[kind] = jsonschema_rs.JsonTextValidator({**schema, "properties": narrowed})
    return out


def warm() -> None:
    """Compile the validators now (for a process that forks workers after)."""
    _validators()


# The type a log's next line most likely has: a session starts, the navigator starts, decisions.
_NEXT = {"session_start": "navigator_startup", "navigator_startup": "decision"}


class TextCheck:
    """The fast check over one file's lines. It tries first the type a log's next line most
    likely has (`_NEXT`), then the one a regex reads off the line."""

    __slots__ = ("_expect", "_guard", "_validators")

    def __init__(self, blob: bytes) -> None:
        self._guard = may_overflow(blob)  # then every line is tested on its own
        self._validators = _validators()
        self._expect = "session_start"

    def kind(self, line: bytes) -> str | None:
        """The record type of `line` when the check vouches for it; None: ask the reference
        path."""
        if line[:1] != b"{" or (self._guard and may_overflow(line)):
            return None
        try:
            kind = self._expect
            if not self._validators[kind].is_valid(line):
                found = _TYPE.search(line)
                if found is None:
                    return None
                kind = found.group(1).decode("ascii")
                check = self._validators.get(kind)
                if kind == self._expect or check is None or not check.is_valid(line):
                    return None
        except ValueError:  # not JSON at all: the reference path names the defect
            return None
        self._expect = _NEXT.get(kind, kind)
        return kind
