"""The fast check: a line's JSON text validated by jsonschema-rs, no Python object built.

orjson's parse alone costs about as much per record as jsonschema-rs parsing *and* validating
the bytes, because it builds a hundred Python objects a decision. So `validate` asks this check
first, and it only ever vouches: a line it accepts is one the reference path (orjson, then the
compiled validator of `schema.py`) accepts too, and a line it cannot vouch for goes that path,
which says why, in the messages it always gave. Where the two could disagree it steps aside:

- a number beyond a double (``1e400``): jsonschema-rs reads numbers exactly, orjson refuses the
  line. Such a number has an exponent of three digits or a run of 200 digits (at most 199
  before an exponent of at most 99 stays finite), so a file whose text holds neither needs no
  per-line test, and in one that does each such line is left to the reference path;
- anything before the ``{`` (a byte-order mark orjson refuses, whitespace): only lines that
  start with ``{`` are checked.

Everything else on which they could differ makes jsonschema-rs the stricter one, which costs
only speed: nesting beyond 128 levels, decimals beyond a double's precision (exact comparison
with bounds that are doubles can only reject more), a ``$`` in a pattern (end of text in both:
fastjsonschema writes it as ``\\Z``). `tests/test_audit_textcheck.py` holds both to the same
verdicts over the fixtures and mutated records.
"""

from __future__ import annotations

import re
from functools import cache
from typing import Any

import jsonschema_rs

from sasctl.audit.schema import audit_schema

# Digits become "0", exponent markers "e", signs vanish: an exponent of 3+ digits is then
# "e000" and a long number a run of "0"s. Text inside strings can match too; that only sends
# a line to the reference path.
_NUMBERS = bytes(48 if 48 <= b <= 57 else 101 if b in (69, 101) else 32 for b in range(256))
_LONG_EXPONENT = b"e000"
_LONG_DIGITS = b"0" * 200
_TYPE = re.compile(rb'"_type"\s*:\s*"([A-Za-z_]{1,64})"')


def may_overflow(text: bytes) -> bool:
    """True when `text` may hold a number that a double cannot (orjson refuses those)."""
    marks = text.translate(_NUMBERS, b"+-")
    return _LONG_EXPONENT in marks or _LONG_DIGITS in marks


@cache
def _validators() -> dict[str, jsonschema_rs.JsonTextValidator]:
    """Per record type, the whole schema with `_type` narrowed to that type: a line one of
    them accepts is valid under the schema and of that type, read from its own parse."""
    schema = audit_schema()
    out: dict[str, jsonschema_rs.JsonTextValidator] = {}
    for kind in schema["properties"]["_type"]["enum"]:
        narrowed: dict[str, Any] = {**schema["properties"], "_type": {"const": kind}}
        out[kind] = jsonschema_rs.JsonTextValidator({**schema, "properties": narrowed})
    return out


def warm() -> None:
    """Compile the validators now (for a process that forks workers after)."""
    _validators()


class TextCheck:
    """The fast check over one file's lines; it expects runs of one record type (a log is a
    startup or two, then decisions) and tries the last type it saw first."""

    __slots__ = ("_guard", "_last", "_validators")

    def __init__(self, blob: bytes) -> None:
        self._guard = may_overflow(blob)  # then every line is tested on its own
        self._validators = _validators()
        self._last = "decision"

    def kind(self, line: bytes) -> str | None:
        """The record type of `line` when the check vouches for it; None: ask the reference
        path."""
        if line[:1] != b"{" or (self._guard and may_overflow(line)):
            return None
        try:
            if self._validators[self._last].is_valid(line):
                return self._last
            found = _TYPE.search(line)
            if found is None:
                return None
            guess = found.group(1).decode("ascii")
            check = self._validators.get(guess)
            if guess == self._last or check is None or not check.is_valid(line):
                return None
        except ValueError:  # not JSON at all: the reference path names the defect
            return None
        self._last = guess
        return guess
