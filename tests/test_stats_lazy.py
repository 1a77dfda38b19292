"""Stats on a lazy plan: per-decision listings are bounded (the first and last LISTED, the rest
counted and said), and what is listed is what the unbounded listing would show there."""

from __future__ import annotations

from pathlib import Path

import pytest

from sasctl.stats import tables
from sasctl.stats.results import compute
from sasctl.views.stats import learning_view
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
