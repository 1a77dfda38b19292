"""Our extractors against the memory files the authors published (fixtures/dataset/data/memory).

The published files come from a longer history than the public logs, so counts differ; but
their M5 is a per-decision record of that history, and feeding it to our M1 and M3 extractors
must reproduce their M1 and M3 (the semantics), and our field names must be theirs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import orjson
import polars as pl
import pytest

from sasctl.audit import read_logs
from sasctl.audit.columns import CONTEXT, DECISION, schema
from sasctl.env import default_env
from sasctl.extract import ExtractOptions, extract_memory
from sasctl.extract.frame import USED, prepare
from sasctl.extract.m1 import extract_m1
from sasctl.extract.m3 import extract_m3
from tests.conftest import DATASET, MEMORY
from tests.memory_logs import hand_logs

# Every published record's timestamp is before this: the published history ends with
# session A (2026-04-23 10:07 UTC), so session A's logs are part of it.
PUBLISHED_UNTIL = 1776938828.94


def published(name: str) -> list[dict[str, Any]]:
    return [orjson.loads(line) for line in (MEMORY / name).read_bytes().splitlines()]


def frame_from_published_m5() -> pl.DataFrame:
    """The published M5 as a decision frame (its fields renamed to the reader's columns)."""
    m5 = pl.read_ndjson(MEMORY / "M5_task_history.jsonl")
    d = (
        m5.rename(
            {
                "outcome": "nav_outcome",
                "duration_s": "nav_total_s",
                "confidence": "confirmation_confidence",
            }
        )
        .with_columns(pl.col("platform_id").replace("unknown", None))
        .with_row_index("line")
        .with_columns(file=pl.lit("M5"), line=pl.col("line").cast(pl.Int64))
    )
    types = schema(CONTEXT + DECISION)
    missing = [pl.lit(None, dtype=types[c]).alias(c) for c in USED if c not in d.columns]
    return prepare(d.with_columns(missing))


@pytest.fixture(scope="module")
def ours(tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[dict[str, Any]]]:
    env = default_env()
    opts = ExtractOptions(env.policy.promotion, ("xplorer-b", "xplorer-c"))
    public = extract_memory(read_logs([DATASET]), env, opts)
    hand = extract_memory(read_logs(hand_logs(tmp_path_factory.mktemp("h"))), env, opts)
    return {
        "M1": public.m1,
        "M2": hand.m2,  # the public logs yield no pattern (see test_memory_golden)
        "M3": public.m3,
        "M4": list(public.m4.values()),
        "M5": public.published_m5().to_dicts(),
    }


@pytest.mark.parametrize(
    ("cat", "name"),
    [
        ("M1", "M1_environment.jsonl"),
        ("M2", "M2_temporal_patterns.jsonl"),
        ("M3", "M3_operator_preferences.jsonl"),
        ("M4", "M4_platform_capabilities.jsonl"),
        ("M4", "M4_xplorer-b.jsonl"),
        ("M5", "M5_task_history.jsonl"),
    ],
)
def test_field_names_are_the_published_ones(
    ours: dict[str, list[dict[str, Any]]], cat: str, name: str
) -> None:
    theirs = {frozenset(r) for r in published(name)}
    assert len(theirs) == 1
    assert {frozenset(r) for r in ours[cat]} == theirs


def test_m3_from_published_m5_reproduces_published_m3() -> None:
    """All 45 records: key, node, frequency, consistency, methods, last, promotion, order."""
    m3 = extract_m3(frame_from_published_m5(), default_env().policy.promotion)
    assert m3 == published("M3_operator_preferences.jsonl")


def test_m1_from_published_m5_reproduces_published_m1() -> None:
    # The published M5 carries no confirmation payload, so position_distribution (from the
    # identified objects) is checked separately below.
    m1 = extract_m1(frame_from_published_m5(), default_env(), by_platform=True)
    theirs = published("M1_environment.jsonl")
    for a, b in zip(m1, theirs, strict=True):
        a.pop("position_distribution")
        b.pop("position_distribution")
        assert a == b


def test_position_distribution_rule_on_session_a() -> None:
    """Session A is part of the published history: every count we derive from it is at most
    the published one, and the POIs whose visits all lie in session A match exactly."""
    d = prepare(read_logs([DATASET / "session_a"]).decisions).filter(
        pl.col("timestamp") <= PUBLISHED_UNTIL
    )
    ours = {r["obj_id"]: r["position_distribution"] for r in extract_m1(d, default_env(), False)}
    theirs = {r["obj_id"]: r["position_distribution"] for r in published("M1_environment.jsonl")}
    for obj, dist in ours.items():
        assert all(n <= theirs[obj].get(pos, 0) for pos, n in dist.items()), obj
    exact = ["lab_cb204", "plant_1", "lab_chair", "window_south", "restroom_men", "lab_cb202"]
    assert {o: ours[o] for o in exact} == {o: theirs[o] for o in exact}
    assert ours["plant_3"] == {"center": 6, "left": 5}  # published adds one "right"


def test_published_promotions_follow_the_criteria() -> None:
    """Every published ready flag is the three criteria applied to the published counts."""
    for r in published("M3_operator_preferences.jsonl"):
        meets = (
            r["frequency"] >= 3
            and r["consistency"] >= 0.8
            and r["method_distribution"].get("L3b_vlm", 0) >= 1
        )
        assert r["ready_for_l3a_promotion"] is meets, r["instruction_examples"]


def test_deterministic_instructions_are_never_promoted(tmp_path: Path) -> None:
    env = default_env()
    mem = extract_memory(read_logs([DATASET]), env, ExtractOptions(env.policy.promotion))
    for r in mem.m3:
        if set(r["method_distribution"]) == {"L3a_deterministic"}:
            assert r["ready_for_l3a_promotion"] is False
    assert any(
        r["frequency"] >= 3 and set(r["method_distribution"]) == {"L3a_deterministic"}
        for r in mem.m3
    )
