"""The reader: one decision frame, typed columns, governing startup, tolerance of bad lines."""

from __future__ import annotations

from pathlib import Path

import polars as pl

from sasctl.audit import read_logs
from sasctl.audit.columns import CONTEXT, DECISION, STARTUP
from tests.conftest import AC_LOGS, DATASET, FIXTURES

BROKEN = FIXTURES / "logs" / "broken"


def test_dataset_frames() -> None:
    log = read_logs([AC_LOGS])
    d = log.decisions
    assert d.height == 165 and log.startups.height == 17
    assert d.columns == [c for c, _, _ in CONTEXT + DECISION]
    assert log.startups.columns == [c for c, _, _ in STARTUP]
    counts = dict(d.group_by("session_group").len().sort("session_group").iter_rows())
    assert counts == {"session_a": 85, "session_b": 76, "session_c": 4}
    assert d["resolve_ms"].dtype == pl.Float64 and d["node_id"].dtype == pl.Int64
    assert d["resolve_ms"].null_count() == 0 and d["platform_id"].null_count() == 0
    assert log.issues == []


def test_each_decision_carries_its_governing_digest() -> None:
    d = read_logs([AC_LOGS]).decisions
    zero = d.filter(pl.col("file").str.ends_with("audit_20260423_125344.jsonl"))
    assert zero.height == 2
    assert set(zero["memory_digest_hash"]) == {"41c0a9e7c78a34df6c0fb4f07f43f1e0"}
    assert set(zero["m3_preferences_count"]) == {0}
    b = d.filter(pl.col("session_group") == "session_b")
    assert set(b["memory_digest_hash"]) == {"97241265217eb4b08e26fb718eb21f40"}
    assert set(b["schema_version"]) == {"2.0"} and set(b["platform_id"]) == {"xplorer-b"}


def test_flattened_fields_match_the_record() -> None:
    d = read_logs([DATASET / "session_b" / "audits" / "audit_20260423_143541.jsonl"]).decisions
    first = d.row(0, named=True)
    assert first["line"] == 3 and first["session_id"] == "20260423_143541"
    assert first["instruction"] == "go to a place to take a short break for personal needs"
    assert first["resolution_method"] == "L3a_m3_preference" and first["node_id"] == 0
    assert (
        first["m3_jaccard"] == 1.0
        and first["m3_preference_idx"] == 1
        and first["m3_frequency"] == 17
    )
    assert first["start_x"] == 2.2962 and first["end_yaw"] == -1.546
    assert first["xy_error_m"] == 0.272 and first["nav_total_s"] == 28.88
    assert first["confirmed"] is True and first["confirmation_method"] == "pose_based"


def test_bad_lines_are_issues_and_the_rest_is_read() -> None:
    log = read_logs([BROKEN])
    kinds = {i.kind for i in log.issues}
    assert {
        "truncated_line",
        "invalid_utf8",
        "invalid_json",
        "not_an_object",
        "blank_line",
        "empty_file",
        "decision_before_startup",
        "unknown_type",
    } <= kinds
    garbage = log.decisions.filter(pl.col("file").str.ends_with("r05_garbage_line.jsonl"))
    assert garbage.height == 3  # the garbage line is skipped, the three decisions are read
    truncated = log.decisions.filter(pl.col("file").str.ends_with("r07_truncated_last_line.jsonl"))
    assert truncated.height == 2


def test_wrong_types_become_null_not_a_crash() -> None:
    d = read_logs(
        [BROKEN / "s14_node_id_string.jsonl", BROKEN / "s19_timestamp_string.jsonl"]
    ).decisions
    assert d.height == 6
    assert d.filter(pl.col("file").str.contains("s14"))["node_id"].null_count() == 1
    assert d.filter(pl.col("file").str.contains("s19"))["timestamp"].null_count() == 1


def test_decision_before_startup_has_no_governing_startup() -> None:
    d = read_logs([BROKEN / "r03_decision_before_startup.jsonl"]).decisions
    assert d["schema_version"].to_list()[0] is None
    assert d["schema_version"].to_list()[1] == "2.0"


def test_schema_2_1_missing_optionals_are_null() -> None:
    d = read_logs([FIXTURES / "logs" / "v2_1"]).decisions
    assert d["resolution_method"].to_list() == [
        "escalated",
        "L3b_vlm_negation_blocked",
        "L3a_deterministic",
    ]
    assert d["node_id"].to_list() == [None, -1, 5]
    assert d["nav_total_s"].to_list()[:2] == [None, None]
    assert d["negation_markers"].to_list()[1] == ["nu"]
    assert d["schema_version"].unique().to_list() == ["2.1"]


def test_globs_and_explicit_files(tmp_path: Path) -> None:
    pattern = str(DATASET / "session_c" / "audits" / "pair1_*.jsonl")
    assert read_logs([pattern]).decisions.height == 2
    assert (
        read_logs([DATASET / "session_c" / "audits" / "pair2_B_cb203.jsonl"]).decisions.height == 1
    )
