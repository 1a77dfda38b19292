"""validate's fast check (jsonschema-rs over a line's bytes) vouches only for what the reference
path accepts: orjson's parse, then the compiled validator the report has always used."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import fastjsonschema
import orjson
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sasctl.audit import validate as validate_mod
from sasctl.audit.lines import Issue, decode_line, read_lines
from sasctl.audit.schema import _validator, audit_schema, violations
from sasctl.audit.textcheck import TextCheck, may_overflow
from sasctl.audit.validate import validate_file
from tests.conftest import DATASET, FIXTURES, GOLDEN
from tests.test_audit_schema_specialised import _variants

REAL = (
    sorted(DATASET.glob("session_*/audits/*.jsonl"))
    + sorted(DATASET.glob("session_e/*/logs/*.jsonl"))
    + sorted((FIXTURES / "logs" / "v2_1").glob("*.jsonl"))
    + sorted((FIXTURES / "logs" / "v2_2").glob("*.jsonl"))
)
EVERY_FIXTURE = sorted(FIXTURES.rglob("*.jsonl")) + sorted(GOLDEN.rglob("*.jsonl"))
KINDS = audit_schema()["properties"]["_type"]["enum"]


def reference(line: bytes) -> str | None:
    """The reference verdict: the record's type when valid, None when not (`violations` is
    empty exactly when the compiled validator accepts; asking it alone skips jsonschema's
    wording of the errors)."""
    item = decode_line("x", 1, line)
    if isinstance(item, Issue):
        return None
    kind = item.data.get("_type")
    check = _validator(item.data, kind) if isinstance(kind, str) else None
    if check is None:
        assert violations(item.data)  # no type, or one the schema does not know
        return None
    try:
        check(item.data)
    except fastjsonschema.JsonSchemaValueException:
        return None
    return str(kind)


def fast(line: bytes, hint: str = "decision") -> str | None:
    check = TextCheck(line)
    check._expect = hint  # the type it tries first: try each
    return check.kind(line)


def records() -> list[dict[str, Any]]:
    out = []
    for f in REAL:
        out += [r.data for r in read_lines(f) if not isinstance(r, Issue)]
    return out


RECORDS = records()
DECISIONS = [r for r in RECORDS if r.get("_type") == "decision"]


def test_the_real_logs_are_vouched_for_whatever_type_is_tried_first() -> None:
    kinds = {r["_type"] for r in RECORDS}
    assert kinds == set(KINDS)  # 2.1 and 2.2 logs carry shutdown records
    assert any(r.get("resolution_method") == "L3a_semantic" for r in DECISIONS)
    for rec in RECORDS:
        for hint in KINDS:
            for text in (orjson.dumps(rec), json.dumps(rec).encode()):
                assert fast(text, hint) == rec["_type"], (hint, rec)


def test_every_fixture_line_gets_the_reference_verdict() -> None:
    seen = {True: 0, False: 0}
    for path in EVERY_FIXTURE:
        for raw in path.read_bytes().split(b"\n"):
            want = reference(raw)
            assert fast(raw) == want, (path, raw[:120])
            seen[want is not None] += 1
    assert seen[True] > 500 and seen[False] > 50


def test_method_variants_get_the_reference_verdict() -> None:
    seen = {True: 0, False: 0}
    for rec in DECISIONS[:: max(1, len(DECISIONS) // 12)]:
        for m in _variants(rec):
            text = orjson.dumps(m)
            want = reference(text)
            assert fast(text) == want, (m["resolution_method"], m["node_id"], m.get("extra"))
            seen[want is not None] += 1
    assert seen[True] and seen[False]


BASE = orjson.dumps(DECISIONS[0])[:-1]  # a valid decision without its closing brace


@pytest.mark.parametrize(
    "text",
    [
        b"\xef\xbb\xbf" + orjson.dumps(DECISIONS[0]),  # a byte-order mark: orjson refuses it
        b" " + orjson.dumps(DECISIONS[0]),
        BASE + b',"x":1e400}',  # beyond a double: jsonschema-rs reads it exactly, orjson refuses
        BASE + b',"x":-1E+309}',
        BASE + b',"x":' + b"9" * 400 + b"}",
        BASE + b',"x":' + b"1" * 250 + b"e99}",
        BASE + b',"x":"\\ud800"}',  # a lone surrogate
        BASE + b',"x":"\xff"}',  # not UTF-8
        BASE + b',"x":"\xed\xa0\x80"}',  # an encoded surrogate
        BASE + b',"x":NaN}',
        BASE + b',"x":1}x',
        BASE + b',"x":' + b"[" * 200 + b"]" * 200 + b"}",  # deeper than jsonschema-rs reads
        BASE + b',"node_id":"5"}',  # a repeated key: the last one counts, in both
        BASE + b',"node_id":5.0}',
        BASE + b',"node_id":2147483648}',
        BASE + b',"node_id":18446744073709551616}',
        BASE + b',"node_id":123456789012345678901234567890}',
        BASE + b',"node_id":4.9999999999999999999}',  # a double's 5.0, not an integer exactly
        BASE + b',"node_id":1e-400}',
        BASE + b',"timestamp":-1e-400}',
        BASE + b',"platform_id":"xplorer\\n"}',  # `$`/end of text: no newline before it
        BASE + b',"images":{"a_bytes\\n":"s"}}',
        BASE + b',"images":{"a_md5":"' + b"0" * 32 + b'\\n"}}',
        BASE + b',"_type":"navigator_startup"}',
        BASE + b',"_type":"decision ","x":{"_type":"decision"}}',
        b'{"_type":"decision"}',
        b'{"x":{"_type":"shutdown"},"_type":"shutdown","timestamp":1,"platform_id":"p"}',
        b"[" + orjson.dumps(DECISIONS[0]) + b"]",
        b"",
        b"   ",
    ],
)
def test_edge_lines_are_vouched_for_only_when_valid(text: bytes) -> None:
    want = reference(text)
    for hint in KINDS:
        assert fast(text, hint) in (None, want)  # None: left to the reference path


def test_overflow_guard_sees_every_number_a_double_cannot_hold() -> None:
    assert may_overflow(b"1e400") and may_overflow(b"1E+309") and may_overflow(b"2e-0001")
    assert may_overflow(b"9" * 200) and not may_overflow(b"9" * 199 + b"e99")
    assert not may_overflow(orjson.dumps(DECISIONS[0]))
    assert not may_overflow(b'{"t":1776851616.347924,"x":1.5e+20,"y":-2e-05}')
    assert may_overflow(b'{"a":[1,-0.5E-0400]}') and may_overflow(b"1.25e+0000000000000400 ")


DIGITS = "0123456789"
# JSON numbers of every length that matters: up to 400 digits before the point (310 overflow
# with no exponent), 300 after, exponents of up to 6 digits with leading zeros.
NUMBER_TEXT = st.builds(
    lambda sign, lead, whole, frac, exp: sign + (lead + whole if lead != "0" else "0") + frac + exp,
    st.sampled_from(["", "-"]),
    st.sampled_from("0123456789"),
    st.sampled_from(range(401)).flatmap(lambda n: st.text(DIGITS, min_size=n, max_size=n)),
    st.one_of(st.just(""), st.text(DIGITS, min_size=1, max_size=300).map(lambda d: "." + d)),
    st.one_of(
        st.just(""),
        st.tuples(
            st.sampled_from(["e", "E", "e+", "e-", "E+", "E-"]),
            st.text(DIGITS, min_size=1, max_size=6),
        ).map("".join),
    ),
)


# A number as it can sit in a line: before a comma, a bracket, a brace or whitespace.
PLACES = ['{{"z":[{},1]}}', '{{"z":[{}]}}', '{{"z":{}}}', '{{"z":[{} ]}}', '{{"z":{}\n}}']


@settings(max_examples=300, deadline=None)
@given(number=NUMBER_TEXT, place=st.sampled_from(PLACES))
def test_overflow_guard_never_misses_a_number_orjson_refuses(number: str, place: str) -> None:
    text = place.format(number)
    assert orjson.loads(place.format(0)) is not None  # only the number can make it invalid
    try:
        orjson.loads(text)
    except orjson.JSONDecodeError:
        assert may_overflow(text.encode()), text


JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**70), max_value=2**70)
    | st.sampled_from([0, -1, 1, 7, 255, 256, 2**31 - 1, 2**31, -0.0, 5.0, 1e20, 1e308, 0.5])
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8)
    | st.sampled_from(["", "x\n", "2.1", "2.1\n", "0" * 32, "a" * 65, "L3a_semantic", "-"]),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)
KEYS = st.sampled_from(
    [
        "_type", "timestamp", "platform_id", "instruction", "resolution_method", "node_id",
        "nav_outcome", "timing", "validation", "confirmation", "images", "extra", "perception",
        "_seq", "_unrepresentable", "node_name", "cycle_number", "session_id", "version",
        "audit_schema_version", "memory_status", "memory_digest_hash", "vlm_response",
    ]
)  # fmt: skip
SUBKEYS = st.sampled_from(
    [
        "resolve_ms", "allowed", "confirmed", "confirmation_method", "node_id", "start_pose",
        "resolution_step", "semantic_match", "m3_match_info", "start_bytes", "start_md5",
        "a_luminance", "admitted", "negation_forbidden_nodes", "jaccard_score", "x",
        "start_bytes\n", "a_md5\n", "x_luminance\n\n", "_type",
    ]
)  # fmt: skip

# images' patternProperties (`_bytes$`, `_luminance$`, `_md5$`) and a last newline after them
IMAGE_KEYS = ["start_bytes", "start_bytes\n", "a_md5\n", "x_luminance\n", "finish", "b_md5"]


def _set_at(rec: dict[str, Any], path: list[int], value: Any) -> None:
    """Replace the value `path` leads to (an index into sorted keys or items at each level)."""
    node: Any = rec
    for i, step in enumerate(path):
        keys = sorted(node) if isinstance(node, dict) else range(len(node))
        if not keys:
            return
        at = list(keys)[step % len(keys)]
        if i == len(path) - 1 or not isinstance(node[at], dict | list):
            node[at] = value
            return
        node = node[at]


def _dumps(rec: Any, style: int) -> bytes:
    if style == 0:
        try:
            return orjson.dumps(rec)
        except TypeError:  # an integer beyond 64 bits: orjson cannot write it, json can
            pass
    return json.dumps(rec, ensure_ascii=style == 2).encode()


@settings(
    max_examples=400,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    base=st.sampled_from(RECORDS),
    edits=st.lists(
        st.tuples(
            st.sampled_from(["set", "drop", "nest", "walk", "image", "method", "type"]),
            KEYS,
            SUBKEYS,
            JSON_VALUES,
            st.sampled_from(
                audit_schema()["$defs"]["decision"]["properties"]["resolution_method"]["enum"]
                + ["L3a_other", 3]
            ),
            st.lists(st.integers(0, 50), min_size=1, max_size=5),
        ),
        min_size=1,
        max_size=4,
    ),
    style=st.integers(0, 2),
)
def test_mutated_records_get_the_reference_verdict(
    base: dict[str, Any], edits: list[tuple[str, str, str, Any, Any, list[int]]], style: int
) -> None:
    rec = copy.deepcopy(base)
    for op, key, sub, value, method, path in edits:
        if op == "set":
            rec[key] = value
        elif op == "drop":
            rec.pop(key, None)
        elif op == "nest" and isinstance(rec.get(key), dict):
            rec[key][sub] = value
        elif op == "image" and isinstance(rec.get("images"), dict):
            rec["images"][IMAGE_KEYS[len(path) % len(IMAGE_KEYS)]] = value
        elif op == "walk":
            _set_at(rec, path, value)
        elif op == "method":
            rec["resolution_method"] = method
        elif op == "type":  # another record type's schema, or none
            rec["_type"] = [*KINDS, "telemetry", 1][len(path) % (len(KINDS) + 2)]
    text = _dumps(rec, style)
    want = reference(text)
    for hint in KINDS:
        got = fast(text, hint)
        # Sound always; complete except where the overflow guard steps aside (3-digit exponents)
        assert got == want if not may_overflow(text) else got in (None, want), hint


def _report(path: Path) -> tuple[Any, list[str], list[str]]:
    r = validate_file(path)
    return r.records, [str(e) for e in r.errors], [str(w) for w in r.warnings]


class _NoFastCheck:
    def __init__(self, blob: bytes) -> None:
        pass

    def kind(self, line: bytes) -> None:
        return None


def test_reports_equal_the_reference_path_on_every_fixture(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    ours = {p: _report(p) for p in EVERY_FIXTURE}
    monkeypatch.setattr(validate_mod, "TextCheck", _NoFastCheck)
    for p in EVERY_FIXTURE:
        assert _report(p) == ours[p], p
