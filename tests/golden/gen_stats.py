"""Golden outputs of `sasctl stats` on the public logs: every table, test and check.

`outputs()` renders them; `generate()` writes them to fixtures/golden/stats/ (`make golden`)
and tests/test_stats_golden.py compares a fresh rendering against those files.
"""

from __future__ import annotations

from pathlib import Path

from sasctl.fileio import write_atomic
from sasctl.render import json_text
from sasctl.stats.data import analyse
from sasctl.stats.discrepancies import discrepancies
from sasctl.stats.report import render_report
from sasctl.stats.results import compute
from sasctl.stats.sensitivity import sensitivity
from sasctl.views import stats as v
from sasctl.views.stats import report_tables

ROOT = Path(__file__).resolve().parents[2]
DATASET = ROOT / "fixtures" / "dataset" / "data"


def _portable(text: str) -> str:
    # File paths inside the outputs are made relative to the repository root.
    return text.replace(str(ROOT) + "/", "")


def outputs() -> dict[str, str]:
    """File name -> content of every golden output."""
    r = compute(analyse([DATASET]))
    assert r.learning and r.transfer and r.concurrent and r.latency and r.tests
    checks = discrepancies(r)
    views = {
        "learning": v.learning_view(r.learning),
        "transfer": v.transfer_view(r.transfer),
        "concurrent": v.concurrent_view(r.concurrent),
        "latency": v.latency_view(r.latency),
        "fastpath": v.fastpath_view(r.fastpath),
        "tests": v.tests_view(r.tests),
        "discrepancies": v.discrepancies_view(checks),
    }
    files = {
        f"{name}.json": json_text(view.raw if view.json is None else view.json) + "\n"
        for name, view in views.items()
    }
    sens = sensitivity(r.analysis, DATASET / "memory")
    files["sensitivity.json"] = json_text(v.sensitivity_json(sens)) + "\n"
    files["funnel.csv"] = v.funnel_view(r.funnel).csv_text or ""
    files["report.md"] = render_report(r, (), checks, report_tables(r, sens))
    return {k: _portable(text) for k, text in files.items()}


def generate(out_dir: Path) -> None:
    """Write fixtures/golden/stats/*."""
    for name, text in outputs().items():
        write_atomic(out_dir / "stats" / name, text.encode())
