"""Which text may hold a JSON number that a double cannot: orjson refuses such a line, while
jsonschema-rs and msgspec's skipping decoder do not. Both fast paths (`textcheck` for validate,
`fastpath` for the reader) step aside for it, by this one test.

Such a number has an exponent of three digits or a run of 200 digits (199 before an exponent of
at most 99 stay finite). The test is a byte scan with no parse: it may name a line that holds
no such number (text inside a string can look like one), which only sends that line to the
careful path; it never misses one.
"""

from __future__ import annotations

# Digits become "0", exponent markers "e", what may follow a number (`,` `}` `]`, whitespace)
# "t", the rest " ", and signs go: an exponent of 3+ digits is then "e000…t", which the hex
# digits of an MD5 (always followed by a quote) never are. Text inside strings can look the
# same; that only sends a line to the reference path.
_NUMBERS = bytes(
    48 if 48 <= b <= 57 else 101 if b in b"eE" else 116 if b in b",}] \t\r\n" else 32
    for b in range(256)
)
_SIGNS = b"+-"
# A JSON number's exponent follows a digit (`1e5`, `1.5e5`; `.e5` and `e5` are not numbers,
# which both parsers refuse), so the scan looks for a digit too: the longer needle skips
# further through the text (~12% of the scan's time on fleet logs).
_EXPONENT = b"0e000"
_LONG_DIGITS = b"0" * 200
_SCAN = 64  # an exponent with more digits than this is taken to overflow


def may_overflow(text: bytes) -> bool:
    """True when `text` may hold a number that a double cannot (orjson refuses those)."""
    marks = text.translate(_NUMBERS, _SIGNS)
    if _LONG_DIGITS in marks:
        return True
    at = marks.find(_EXPONENT)
    while at >= 0:
        if marks[at + 2 : at + 2 + _SCAN].lstrip(b"0")[:1] in (b"t", b""):
            return True
        at = marks.find(_EXPONENT, at + 1)
    return False
