"""The reader's fast path (msgspec) gives exactly the reference path's frames, or declines."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import orjson
import polars as pl
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from polars.testing import assert_frame_equal

from sasctl.audit import read_logs
from sasctl.audit.columns import CONTEXT
from sasctl.audit.fastpath import read_fast
from sasctl.audit.reader import _read_slow, session_group
from tests.conftest import DATASET, FIXTURES, GOLDEN
from tests.memory_logs import hand_logs

AUDITS = sorted(DATASET.glob("session_*/audits/*.jsonl"))
# Session E's real 2.1 logs (images with integer sizes, null start poses): one file per day
# and platform is enough to pin the fast path to the reference on them.
SESSION_E = sorted(DATASET.glob("session_e/*/logs/*.jsonl"))[::20]
OTHERS = sorted((FIXTURES / "logs").rglob("*.jsonl")) + sorted(GOLDEN.rglob("*.jsonl"))


def same_as_reference(path: Path) -> bool:
    """True when the fast path read the file (and agreed); False when it declined."""
    group = session_group(path)
    fast = read_fast(str(path), path.read_bytes(), group, path.stem)
    if fast is None:
        return False
    d, s, issues, counts = _read_slow(path, group)
    assert_frame_equal(fast.decisions, d)
    assert_frame_equal(fast.startups, s)
    assert fast.issues == issues and fast.counts == counts
    return True


@pytest.mark.parametrize("path", AUDITS + SESSION_E, ids=lambda p: p.name)
def test_dataset_logs_take_the_fast_path(path: Path) -> None:
    assert same_as_reference(path)


@pytest.mark.parametrize("path", OTHERS, ids=lambda p: p.name)
def test_fixture_files_agree_or_fall_back(path: Path) -> None:
    same_as_reference(path)


def test_bad_files_fall_back(tmp_path: Path) -> None:
    broken = FIXTURES / "logs" / "broken"
    declined = {p.name for p in broken.glob("*.jsonl") if not same_as_reference(p)}
    assert {
        "r01_array_line.jsonl",
        "r02_blank_line.jsonl",
        "r04_empty_file.jsonl",
        "r05_garbage_line.jsonl",
        "r06_invalid_utf8.jsonl",
        "r07_truncated_last_line.jsonl",
        "s14_node_id_string.jsonl",  # a wrong type: polars would not null it
        "s19_timestamp_string.jsonl",
    } <= declined
    lone = tmp_path / "surrogate.jsonl"
    lone.write_bytes(AUDITS[0].read_bytes().replace(b"toilet_m", b"toilet\\ud800m", 1))
    assert not same_as_reference(lone)


def test_hand_logs_and_projection(tmp_path: Path) -> None:
    logs = hand_logs(tmp_path)
    assert all(same_as_reference(p) for p in logs)
    full = read_logs(logs).decisions
    cols = ["node_id", "confirmed", "identified_objects"]
    part = read_logs(logs, columns=cols).decisions
    assert part.columns == [c for c, _, _ in CONTEXT] + cols
    assert_frame_equal(part, full.select(part.columns))
    with pytest.raises(ValueError, match="no such decision-frame column: nope"):
        read_logs(logs, columns=["nope"])


RECORD = orjson.loads(
    next(
        line
        for line in (DATASET / "session_a" / "audits" / "audit_20260422_133920.jsonl")
        .read_bytes()
        .splitlines()
        if b'"L3b_vlm"' in line
    )
)
STARTUP = orjson.loads(AUDITS[0].read_bytes().splitlines()[1])


def leaf_paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(obj, dict):
        out = [prefix] if prefix else []
        for k, v in obj.items():
            out += leaf_paths(v, (*prefix, k))
        return out
    if isinstance(obj, list):
        out = [prefix]
        for i, v in enumerate(obj):
            out += leaf_paths(v, (*prefix, i))
        return out
    return [prefix]


PATHS = leaf_paths(RECORD)
JSON = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner),
    max_leaves=5,
)


def put(obj: Any, path: tuple[Any, ...], value: Any, delete: bool) -> None:
    for step in path[:-1]:
        obj = obj[step]
    if delete and isinstance(obj, dict):
        del obj[path[-1]]
    else:
        obj[path[-1]] = value


STARTUP_PATHS = leaf_paths(STARTUP)


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data(), on_startup=st.booleans())
def test_mutated_records_agree_or_fall_back(
    tmp_path: Path, data: st.DataObject, on_startup: bool
) -> None:
    """Random values of random JSON types at random places of a decision or a startup."""
    target = copy.deepcopy(STARTUP if on_startup else RECORD)
    paths = STARTUP_PATHS if on_startup else PATHS
    edits = data.draw(
        st.lists(st.tuples(st.sampled_from(paths), JSON, st.booleans()), min_size=1, max_size=3)
    )
    for path, value, delete in edits:
        try:
            put(target, path, value, delete)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit removed the parent
    lines = [target, RECORD, RECORD] if on_startup else [STARTUP, RECORD, target, RECORD]
    path = tmp_path / "mutated.jsonl"
    # json, not orjson: it writes integers beyond 64 bits, which the reader must survive
    path.write_text("".join(json.dumps(r) + "\n" for r in lines))
    same_as_reference(path)


@pytest.mark.parametrize(
    "edit",
    [
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": NaN}'),
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": "\xff"}'),
        (b'"node_id": 21,', b'"node_id": 21, "node_id": 22,'),
        (b'"node_id": 21,', b'"node_id": 12345678901234567890,'),
        (b'"node_name": "plant_1",', b'"node_name": 12345678901234567890123,'),
        (b'"timestamp": 1776854848.8064106,', b'"timestamp": 12345678901234567890123,'),
        (b'"_seq": 10,', b'"_seq": -0,'),
        (b'"_type": "decision"', b'"_type": "navigator_\\u0073tartup"'),
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c"} {"_type": "decision"}'),
    ],
    ids=[
        "nan",
        "bad-utf8",
        "dup-key",
        "big-node",
        "big-name",
        "big-ts",
        "neg-zero",
        "escaped",
        "two",
    ],
)
def test_edge_lines(tmp_path: Path, edit: tuple[bytes, bytes]) -> None:
    src = DATASET / "session_a" / "audits" / "audit_20260422_133920.jsonl"
    lines = src.read_bytes().splitlines(keepends=True)
    i = next(n for n, ln in enumerate(lines) if b'"Take me to the farthest plant"' in ln)
    assert edit[0] in lines[i]
    lines[i] = lines[i].replace(edit[0], edit[1], 1)
    path = tmp_path / "edge.jsonl"
    path.write_bytes(b"".join(lines))
    same_as_reference(path)


@pytest.mark.parametrize(
    ("old", "new", "fast"),
    [
        # numbers beyond a double in a field the frames skip: orjson rejects the line
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": 1e400}', False),
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": -2E+309}', False),
        (
            b'"platform_id": "xplorer-c"}',
            b'"platform_id": "xplorer-c", "z": 1' + b"0" * 320 + b"}",
            False,
        ),
        (
            b'"platform_id": "xplorer-c"}',
            b'"platform_id": "xplorer-c", "z": 9' + b"9" * 250 + b".5e60}",
            False,
        ),
        # look-alikes that are fine: a 3-digit exponent in range, a digest, a long digit string
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": 1.5e+300}', True),
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": "5e845e123"}', True),
        (
            b'"platform_id": "xplorer-c"}',
            b'"platform_id": "xplorer-c", "z": "' + b"7" * 400 + b'"}',
            True,
        ),
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": 1e-400}', True),
        # what msgspec checks itself, in a skipped field and in a read one
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c", "z": "\\udc00"}', False),
        (b'"node_name": "plant_1",', b'"node_name": "plant\\ud800",', False),
        (
            b'"platform_id": "xplorer-c"}',
            b'"platform_id": "xplorer-c", "z": "\xed\xa0\x80"}',
            False,
        ),
        (b'"node_id": 21,', b'"node_id": 21.0,', False),
        (b'"platform_id": "xplorer-c"}', b'"platform_id": "xplorer-c"}\r', True),
    ],
)
def test_number_and_text_edges(tmp_path: Path, old: bytes, new: bytes, fast: bool) -> None:
    """The text checks left to the fast path: declined exactly where orjson refuses the line
    (or the value needs the reference's coercion), taken where the look-alike is valid."""
    src = DATASET / "session_a" / "audits" / "audit_20260422_133920.jsonl"
    lines = src.read_bytes().splitlines(keepends=True)
    i = next(n for n, ln in enumerate(lines) if b'"Take me to the farthest plant"' in ln)
    assert old in lines[i]
    lines[i] = lines[i].replace(old, new, 1)
    path = tmp_path / "edge.jsonl"
    path.write_bytes(b"".join(lines))
    assert same_as_reference(path) is fast


def test_startups_mid_file_and_shutdowns_in_a_batch(tmp_path: Path) -> None:
    """A navigator restarted mid-log (a second session_start and startup) and a shutdown at the
    end, in files read together as one batch, read exactly as each file alone."""
    from sasctl.audit.fastpath import Source, read_fast_many

    logs = AUDITS[:4]
    paths = []
    for i, src in enumerate(logs):
        lines = src.read_bytes().splitlines(keepends=True)
        mid = len(lines) // 2
        shutdown = orjson.dumps({"_type": "shutdown", "timestamp": 1.0, "reason": "x"}) + b"\n"
        path = tmp_path / f"restart_{i}.jsonl"
        path.write_bytes(b"".join(lines[:mid] + lines[:2] + lines[mid:] + [shutdown]))
        paths.append(path)
        assert same_as_reference(path)
    batch = [Source(str(p), p.read_bytes(), session_group(p), p.stem) for p in paths]
    together = read_fast_many(batch)
    assert together is not None
    alone = [read_fast(str(p), p.read_bytes(), session_group(p), p.stem) for p in paths]
    assert_frame_equal(together.decisions, pl.concat([a.decisions for a in alone if a]))
    assert_frame_equal(together.startups, pl.concat([a.startups for a in alone if a]))


@pytest.mark.parametrize("first", [b"null", b" null", b"{} null", b"true", b'"x"', b"[]"])
def test_non_object_lines_never_reach_arrow(tmp_path: Path, first: bytes) -> None:
    """Non-object lines (pyarrow 26 segfaulted on a top-level `null` first row) fall back."""
    path = tmp_path / "audit.jsonl"
    path.write_bytes(first + b"\n" + AUDITS[0].read_bytes())
    code = (
        "import sys; from sasctl.audit import read_logs; "
        "log = read_logs([sys.argv[1]]); print(log.decisions.height, len(log.issues))"
    )
    r = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-500:]
    assert same_as_reference(path) is False


def _reference(files: list[Path]) -> tuple[Any, Any, list[Any], dict[str, int]]:
    import polars as pl

    parts = [_read_slow(p, session_group(p)) for p in files]
    counts: dict[str, int] = {}
    for _, _, _, c in parts:
        for k, n in c.items():
            counts[k] = counts.get(k, 0) + n
    return (
        pl.concat([d for d, _, _, _ in parts], how="vertical"),
        pl.concat([s for _, s, _, _ in parts], how="vertical"),
        [i for _, _, issues, _ in parts for i in issues],
        counts,
    )


def test_batched_files_read_as_each_alone(tmp_path: Path) -> None:
    # Clean and unclean files interleaved, issues in several files (unknown types, decisions
    # before a startup, session ids from session_start or the stem): one batched read_logs
    # equals reading each file by the reference path, in order.
    logs = hand_logs(tmp_path / "hand")
    broken = sorted((FIXTURES / "logs" / "broken").glob("*.jsonl"))
    odd = tmp_path / "odd"
    odd.mkdir()
    first = AUDITS[0].read_bytes().split(b"\n")
    (odd / "a_orphan.jsonl").write_bytes(b"\n".join(first[2:6]) + b"\n")
    (odd / "b_unknown.jsonl").write_bytes(
        b"\n".join([*first[:4], b'{"_type": "mystery", "timestamp": 1.0}', *first[4:8]]) + b"\n"
    )
    files = [*AUDITS[:6], *broken, *logs, *sorted(odd.glob("*.jsonl")), *AUDITS[6:]]
    got = read_logs(files)
    d, s, issues, counts = _reference(got.files)
    assert len(got.files) == len(files)
    assert_frame_equal(got.decisions, d)
    assert_frame_equal(got.startups, s)
    assert got.issues == issues and got.counts == counts
    assert any(i.kind == "decision_before_startup" for i in got.issues)
    assert any(i.kind == "unknown_type" for i in got.issues)


def test_object_lists_null_empty_and_absent(tmp_path: Path) -> None:
    """The list-of-objects column built from offsets: null items dropped (as the reference
    drops them) wherever they sit, empty and null lists, absent objects on the way, in one
    batch with the fast path taken; a null item alone, or only nulls, leaves an empty list."""
    labels = [{"label": "a", "position": "left"}, {"label": "b"}]
    variants: list[Any] = [
        [None, *labels],
        [*labels, None],
        [None],
        [None, None],
        [],
        None,
        labels,
        [{"label": None, "position": None}],
        "absent",
        "no-payload",
        "no-confirmation",
    ]
    lines = [STARTUP]
    for v in variants:
        rec = copy.deepcopy(RECORD)
        if v == "absent":
            del rec["confirmation"]["payload"]["identified_objects"]
        elif v == "no-payload":
            rec["confirmation"]["payload"] = None
        elif v == "no-confirmation":
            rec["confirmation"] = None
        else:
            rec["confirmation"]["payload"]["identified_objects"] = v
        lines.append(rec)
    path = tmp_path / "objects.jsonl"
    path.write_bytes(b"".join(orjson.dumps(r) + b"\n" for r in lines))
    assert same_as_reference(path)
    got = read_logs([path]).decisions["identified_objects"].to_list()
    assert (
        got[0] == got[1] == [{"label": "a", "position": "left"}, {"label": "b", "position": None}]
    )
    assert got[2] == got[3] == got[4] == []
    assert got[5] is None and got[8] is None and got[9] is None and got[10] is None


def test_struct_columns_by_field_and_by_tuple_agree() -> None:
    """Narrow structs are read field by field, wide ones by one tuple each: both give the same
    columns, for every struct the decoders use (decision, startup, list items), nulls included."""
    from sasctl.audit import fastpath

    nodes = [fastpath._decoder(tuple(fastpath.DECISION), s)[0] for s in (False, True)]
    seen = []
    while nodes:
        node = nodes.pop()
        seen.append(node.struct)
        nodes += [child for _, _, child in node.fields if child is not None]
        for _, dtype, _ in node.fields:
            if isinstance(dtype, pl.List) and isinstance(dtype.inner, pl.Struct):
                seen.append(fastpath._leaf_item_type(dtype))
    assert any(len(s.__struct_fields__) <= fastpath._BY_FIELD for s in seen)
    assert any(len(s.__struct_fields__) > fastpath._BY_FIELD for s in seen)
    for struct in seen:
        names = struct.__struct_fields__
        values = [struct(), struct(**{n: f"v{i}" for i, n in enumerate(names)}), struct()]
        want = [[getattr(v, n) for v in values] for n in names]
        assert [list(c) for c in fastpath._struct_columns(values, struct)] == want
        # an absent object (None) reads as every field null, by either way
        gaps = [None, *values, None]
        got = fastpath._struct_columns(gaps, struct, struct())
        assert [list(c) for c in got] == [[None, *w, None] for w in want]
        for empty in (None, struct()):
            got = fastpath._struct_columns([], struct, empty)
            assert [list(c) for c in got] == [[] for _ in names]
