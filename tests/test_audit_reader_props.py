"""Property tests: whatever bytes a log holds, the reader never raises and loses no good line."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from sasctl.audit import read_lines, read_logs
from sasctl.audit.lines import Issue, Record
from tests.conftest import DATASET

REAL = (DATASET / "session_c" / "audits" / "pair1_B_fire.jsonl").read_bytes().splitlines()

junk = st.one_of(
    st.binary(max_size=60),
    st.sampled_from(
        [b"", b"   ", b"{", b"[]", b"null", b'"x"', b'{"_type": "telemetry"}', b"\xff\xfe"]
    ),
)
line = st.one_of(st.sampled_from(REAL), junk)


@settings(max_examples=150, deadline=None)
@given(st.lists(line, max_size=12), st.booleans())
def test_reader_never_raises_and_keeps_every_good_line(lines: list[bytes], newline: bool) -> None:
    blob = b"\n".join(lines) + (b"\n" if newline and lines else b"")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "audit.jsonl"
        path.write_bytes(blob)
        items = list(read_lines(path))
        log = read_logs([path])
    records = [i for i in items if isinstance(i, Record)]
    issues = [i for i in items if isinstance(i, Issue)]
    physical = blob.split(b"\n")
    if blob.endswith(b"\n"):
        physical.pop()
    good = [no for no, raw in enumerate(physical, 1) if raw in REAL]
    assert [r.line for r in records if r.line in good] == good
    assert all(i.line is None or 1 <= i.line <= len(physical) for i in issues)
    decisions = sum(1 for no in good if b'"decision"' in physical[no - 1])
    assert log.decisions.height >= decisions
