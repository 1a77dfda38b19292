"""Stats on a lazy plan: per-decision listings are bounded (the first and last LISTED, the rest
counted and said), and what is listed is what the unbounded listing would show there."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import polars as pl
import pytest

from sasctl.stats import tables
from sasctl.stats.data import Selection, in_log_order, ordered
from sasctl.stats.results import compute
from sasctl.views.stats import concurrent_view, learning_view
from tests.conftest import AC_LOGS, run_cli
from tests.stats_helpers import dataset_analysis, dataset_results


def test_table10_lists_the_first_and_last_decisions_beyond_twice_listed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    whole = dataset_results().learning
    assert whole is not None and whole.n == len(whole.rows) == 7 and whole.omitted == 0
    monkeypatch.setattr(tables, "LISTED", 2)
    le = compute(dataset_analysis()).learning
    assert le is not None and le.n == 7 and le.omitted == 3
    assert [r.decision for r in le.rows] == [1, 2, 6, 7]
    assert le.rows == whole.rows[:2] + whole.rows[-2:]
    # The summary is over all seven, listed or not.
    assert (le.correct, le.vlm_ms, le.consistency) == (whole.correct, whole.vlm_ms, 6 / 7)
    view = learning_view(le)
    assert view.json["summary"]["not_listed"] == 3 and view.json["summary"]["n"] == 7
    assert [d["decision"] for d in view.display[:5]] == [1, 2, "… 3 more", 6, 7]
    assert any("first and the last 2 of the 7 decisions" in n for n in view.notes)
    assert "not_listed" not in learning_view(whole).json["summary"]


def test_the_html_evidence_lists_are_bounded_and_say_so(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(tables, "LISTED", 3)
    r = run_cli("stats", "report", AC_LOGS, "--out", str(tmp_path), "--html", "--quiet")
    assert r.returncode in (0, 1), r.stderr
    page = (tmp_path / "report.html").read_text()
    # "all 165 decision records read": 3 listed at each end, 159 said.
    assert "… 159 more records, not listed" in page
    assert "<li>… " in page and "more records, not listed</td></tr>" in page
    md = (tmp_path / "report.md").read_text()
    assert "| … 1 more | not listed |" in md  # Table 10's seven: 3 at each end, one between


def _concurrent_plan(pairs: int) -> pl.LazyFrame:
    """`pairs` pairs of decisions by two robots, each robot's in its own log, in time order."""
    n = 2 * pairs
    robot = ["xplorer-b" if i % 2 else "xplorer-c" for i in range(n)]
    return pl.LazyFrame(
        {
            "session_group": ["session_c"] * n,
            "platform_id": robot,
            "scenario": ["S1"] * n,
            "resolution_method": ["L3a_memory"] * n,
            "timestamp": [f"2025-01-01T00:00:{i:02d}Z" for i in range(n)],
            "file": [f"session_c/{r}.jsonl" for r in robot],
            "line": [i // 2 + 1 for i in range(n)],
            "instruction": [f"go to room {i // 2}" for i in range(n)],
            "node_id": [i // 2 for i in range(n)],
            "correct": [True] * n,
            "nav_outcome": [tables.COMPLETE] * n,
            "memory_digest_hash": ["d1"] * n,
        }
    )


def test_table12_lists_the_first_and_last_pairs_beyond_twice_listed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    a = replace(dataset_analysis(), decisions=_concurrent_plan(7))
    whole = tables.concurrent(a, Selection())
    assert whole.n_pairs == len(whole.pairs) == 7 and whole.omitted == 0
    monkeypatch.setattr(tables, "LISTED", 2)
    c = tables.concurrent(a, Selection())
    assert c.n_pairs == 7 and c.omitted == 3
    assert [p.label for p in c.pairs] == ["1", "2", "6", "7"]
    assert c.pairs == whole.pairs[:2] + whole.pairs[-2:]
    assert [d.instruction for d in c.pairs[2].decisions] == ["go to room 5"] * 2
    # The checks are over every decision, listed or not.
    assert (c.digests, c.single_platform_files, c.all_complete) == (("d1",), True, True)
    view = concurrent_view(c)
    assert view.json["pairs_not_listed"] == 3 and len(view.json["pairs"]) == 4
    assert [d["pair"] for d in view.display] == ["1", "2", "… 3 more (not listed)", "6", "7"]
    assert any("first and the last 2 of the 7 pairs" in n for n in view.notes)
    assert "pairs_not_listed" not in concurrent_view(whole).json


def test_log_order_is_the_file_then_line_order() -> None:
    # File names sort as strings (byte order, not first appearance), lines as numbers, nulls
    # last: the compact key orders rows exactly as sorting on (file, line) does.
    files = ["b/x.jsonl", "a/é.jsonl", None, "a/z.jsonl", "a/é.jsonl", "b/x.jsonl", "a/e.jsonl"]
    plan = pl.LazyFrame({"file": files, "line": [10, 2, 7, 3, 1, 9, 4], "v": range(7)})
    expect = plan.sort("file", "line", nulls_last=True).collect()
    assert in_log_order(plan, "v").equals(expect)
    assert ordered(plan, "v")["v"].to_list() == expect["v"].to_list()
