"""`sasctl stats` as a user runs it: formats, JSON shapes, errors, the report."""

from __future__ import annotations

import hashlib
from pathlib import Path

import orjson
import pytest

from sasctl.stats.data import Selection, analyse
from sasctl.stats.report import render_report
from sasctl.stats.tables import fastpath, funnel, transfer
from sasctl.views.stats import report_tables
from tests.conftest import DATASET
from tests.stats_helpers import cli, dataset_results, decision, write_log


def test_tests_json_is_a_list_with_the_required_keys() -> None:
    p = cli("stats", "tests", str(DATASET), "--format", "json")
    assert p.returncode == 0, p.stderr
    rows = orjson.loads(p.stdout)
    assert isinstance(rows, list) and len(rows) == 12  # the paper's 8, exact p and r beside
    for r in rows:
        assert {"test", "variables", "statistic", "pvalue", "n"} <= r.keys()
    mwu = rows[1]
    assert mwu["test"] == "Mann–Whitney U" and mwu["statistic"] == 231 and mwu["n"] == 40
    assert "continuity" in mwu["method"]
    cp, exact, d = rows[0], rows[2], rows[4]
    assert (round(cp["low"], 3), cp["high"]) == (0.894, 1.0)  # numbers, not only text
    assert exact["test"] == "Mann–Whitney U (exact)" and exact["method"].startswith("exact")
    assert exact["pvalue"] < mwu["pvalue"] and d["low"] < d["statistic"] < d["high"]


def test_transfer_json_rows_on_session_b() -> None:
    p = cli("stats", "transfer", str(DATASET / "session_b"), "--format", "json")
    assert p.returncode == 0, p.stderr
    rows = orjson.loads(p.stdout)
    keys = {"category", "instruction", "n", "method", "node_id", "correct", "resolve_ms_mean",
            "resolve_ms_sd", "nav_success"}  # fmt: skip
    assert all(keys <= r.keys() for r in rows)
    s1 = rows[0]
    assert (s1["category"], s1["n"], s1["node_id"], s1["correct"], s1["nav_success"]) == (
        "Seed-promoted",
        14,
        0,
        14,
        10,
    )
    assert rows[-1]["category"] == "Total" and rows[-1]["n"] == 41


def test_transfer_md_and_csv() -> None:
    md = cli("stats", "transfer", str(DATASET), "--format", "md")
    assert md.returncode == 0, md.stderr
    assert md.stdout.startswith("### Table 11")
    assert "| All M3 |  | 33 | L3a_m3_preference |  | 33/33 | 0.065 |" in md.stdout
    assert "denominator: session_b, xplorer-b, scenario subset" in md.stdout
    csv = cli("stats", "transfer", str(DATASET), "--format", "csv")
    assert csv.stdout.splitlines()[0] == (
        "category,instruction,n,method,node_id,correct,resolve_ms_mean,resolve_ms_sd,nav_success"
    )


@pytest.mark.parametrize(
    "command", ["learning", "concurrent", "latency", "fastpath", "discrepancies", "funnel"]
)
def test_every_table_command_prints_markdown(command: str) -> None:
    p = cli("stats", command, str(DATASET), "--format", "md")
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("### ") and "|---|" in p.stdout


def test_table_format_on_terminal_is_a_rich_table() -> None:
    p = cli("stats", "latency", str(DATASET))
    assert p.returncode == 0, p.stderr
    assert "102,923×" in p.stdout and "┏" in p.stdout


def test_learning_override_selects_another_platform() -> None:
    p = cli("stats", "learning", str(DATASET), "--session", "session_b", "--platform",
                "xplorer-b", "--scenario", "S1", "--format", "json")  # fmt: skip
    # The protocol's method filter (L3b_vlm) still applies: S1 on B never escalated.
    assert p.returncode == 2
    assert "learning: no decisions match (session_b, xplorer-b, scenario S1, L3b_vlm)" in p.stderr
    assert "the logs hold sessions session_a, session_b, session_c" in p.stderr


def test_empty_selection_is_one_line_exit_2() -> None:
    p = cli("stats", "transfer", str(DATASET / "session_a"))
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "use --session" not in p.stderr
    assert "transfer: no decisions match (session_b, xplorer-b, scenario subset)" in p.stderr
    ok = cli("stats", "transfer", str(DATASET / "session_a"), "--session", "all",
                 "--platform", "all", "--format", "json")  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert orjson.loads(ok.stdout)[-1]["n"] == 37


def test_missing_path_and_bad_scenarios(tmp_path: Path) -> None:
    p = cli("stats", "funnel", str(tmp_path / "nope"))
    assert p.returncode == 2 and "no such file or directory" in p.stderr
    bad = tmp_path / "s.json"
    bad.write_text('{"scenarios": [{"id": "S1"}]}')
    p = cli("stats", "funnel", str(DATASET), "--scenarios", str(bad))
    assert p.returncode == 2
    assert f"{bad}: scenarios[0].pattern: expected str" in p.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "a.jsonl").write_text("")
    p = cli("stats", "funnel", str(empty))
    assert p.returncode == 2 and "no decision records" in p.stderr


def test_synthetic_schema_2_1_log_counts_failed_escalations(tmp_path: Path) -> None:
    write_log(
        tmp_path / "session_x" / "audits" / "a.jsonl",
        "xplorer-b",
        [
            decision("go to lab_cb204", "L3a_deterministic", 5),
            decision("Take me somewhere I can sit and relax", "L3b_vlm", 9, vlm_ms=4000.0),
            decision("Take me somewhere I can sit and relax", "escalated", 9),
            decision("go to node 7", "L3a_deterministic", 7),
        ],
        schema="2.1",
    )
    a = analyse([tmp_path])
    rows = {(r.population, r.session): r for r in fastpath(a).rows}
    every = rows[("all records", "session_x")]
    assert (every.fast, every.l3b, every.escalated, every.n) == (2, 1, 1, 4)
    assert every.rate == 0.5 and every.rate_excluding_escalated == pytest.approx(2 / 3)
    sub = rows[("scenario subset", "session_x")]
    assert (sub.fast, sub.n) == (1, 3)
    f = funnel(a)
    assert [r.label for r in f.rows if r.row_type == "outside_scenario_subset"] == ["go to node 7"]
    t = transfer(a, Selection(session="session_x"))
    total = t.rows[-1]
    assert (total.category, total.n, total.method) == ("Total", 3, "mixed")


def test_truncated_line_is_reported_and_the_rest_is_read(tmp_path: Path) -> None:
    log = write_log(
        tmp_path / "session_y" / "x.jsonl",
        "xplorer-c",
        [decision("go to lab_cb204", "L3a_deterministic", 5)],
    )
    with log.open("ab") as fh:
        fh.write(b'{"_type": "decision", "instruction": "go to')
    a = analyse([log])
    assert a.height == 1 and a.decisions.collect().height == 1
    assert len(a.issues) == 1 and f"{log}:4" in a.issues[0]


def _tree_md5(root: Path) -> str:
    h = hashlib.md5()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode() + p.read_bytes())
    return h.hexdigest()


def test_report_writes_markdown_and_figures_and_leaves_inputs_alone(tmp_path: Path) -> None:
    before = _tree_md5(DATASET)
    out = tmp_path / "report"
    p = cli("stats", "report", str(DATASET), "--out", str(out), "--digest-dir",
            str(DATASET / "memory"))  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert _tree_md5(DATASET) == before
    text = (out / "report.md").read_text()
    for heading in ("## Inclusion funnel", "## Fast-path rate", "## Table 10", "## Table 11",
                    "## Latency", "## Table 12", "## Table 13", "## Paper versus logs",
                    "### Discrepancies", "## Sensitivity (beyond the paper)"):  # fmt: skip
        assert heading in text
    figs = sorted(f.name for f in (out / "figures").iterdir())
    stems = ["fig08_learning_cycle", "fig09_resolve_times", "fig10_latency",
             "fig11_navigation_outcomes", "fig_sensitivity"]  # fmt: skip
    assert figs == sorted(f"{s}.{e}" for s in stems for e in ("png", "svg"))
    for s in stems:
        assert f"(figures/{s}.png)" in text
        assert (out / "figures" / f"{s}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert b"<svg" in (out / "figures" / f"{s}.svg").read_bytes()[:500]
    assert "5 figures, 40 checks, 14 discrepancies" in p.stdout
    assert not list(out.rglob("*.tmp"))


def test_report_text_is_deterministic() -> None:
    r = dataset_results()
    from sasctl.stats.discrepancies import discrepancies

    checks = discrepancies(r)
    tables = report_tables(r, None)
    assert render_report(r, (), checks, tables) == render_report(r, (), checks, tables)


def test_report_on_logs_without_the_learning_session_says_what_is_missing() -> None:
    from sasctl.stats.discrepancies import discrepancies
    from sasctl.stats.results import compute

    r = compute(analyse([DATASET / "session_b"]))
    assert r.learning is None and r.latency is None and r.tests is None
    assert r.transfer is not None and r.transfer.rows[-1].n == 41
    text = render_report(r, (), discrepancies(r), report_tables(r, None))
    assert "## Not computed on these logs" in text
    assert "- learning: learning: no decisions match (session_a, xplorer-c" in text
    assert "## Table 11" in text and "## Table 10" not in text
    assert "Not run: give `--digest-dir DIR`" in text


# -- logs outside `session_*` folders: the L3b/L3a sides chosen with --l3b-*/--l3a-* ------------

SIT = "Take me somewhere I can sit and relax"
SIDES = ("--l3b-session", "c_logs", "--l3b-platform", "xplorer-c",
         "--l3a-session", "b_logs", "--l3a-platform", "xplorer-b")  # fmt: skip


def plain_logs(root: Path) -> list[str]:
    """Two robots' logs in plain folders, as `sasctl run --logs` writes them."""
    c_times = (4000.0, 5000.0, 6000.0)
    write_log(root / "c_logs" / "c.jsonl", "xplorer-c",
              [decision(SIT, "L3b_vlm", 9, vlm_ms=t) for t in c_times])  # fmt: skip
    write_log(root / "b_logs" / "b.jsonl", "xplorer-b", [
        decision(SIT, "L3a_m3_preference", 9, resolve_ms=0.05),
        decision(SIT, "L3a_m3_preference", 9, resolve_ms=0.07),
        decision("go to lab_cb204", "L3a_deterministic", 5, resolve_ms=0.01),
    ])  # fmt: skip
    return [str(root / "c_logs"), str(root / "b_logs")]


def test_latency_on_plain_folders_with_the_side_options(tmp_path: Path) -> None:
    p = cli("stats", "latency", *plain_logs(tmp_path), *SIDES, "--format", "json")
    assert p.returncode == 0, p.stderr
    l3b, l3a = orjson.loads(p.stdout)
    assert (l3b["n"], l3b["mean_ms"]) == (3, 5000.0)
    assert l3a["n"] == 2 and l3a["mean_ms"] == pytest.approx(0.06)
    assert l3b["speedup"] == pytest.approx(5000.0 / 0.06)
    assert l3b["selection"] == "c_logs, xplorer-c, scenario S3new, L3b_vlm"
    assert l3a["selection"] == "b_logs, xplorer-b, scenario subset, L3a_m3_preference"


def test_tests_on_plain_folders_with_the_side_options(tmp_path: Path) -> None:
    p = cli("stats", "tests", *plain_logs(tmp_path), *SIDES, "--format", "json")
    assert p.returncode == 0, p.stderr
    rows = orjson.loads(p.stdout)
    assert rows[0]["variables"] == "M3 transfer accuracy on xplorer-b: 2/2"
    mwu = rows[1]
    assert (mwu["statistic"], mwu["n"]) == (6, 5)  # complete separation: U = 3·2


@pytest.mark.parametrize(
    ("command", "empty", "flags", "hint"),
    [
        ("latency", "latency (L3b): no decisions match (session_a, xplorer-c, scenario S3new,",
         "--l3b-session/--l3b-platform", "--l3b-session c_logs"),
        # Table 13 reads the L3a side first.
        ("tests", "tests: no decisions match (session_b, xplorer-b, scenario subset)",
         "--l3a-session/--l3a-platform", "--l3a-session b_logs"),
    ],
)  # fmt: skip
def test_without_the_side_options_the_error_names_them_and_the_logs(
    tmp_path: Path, command: str, empty: str, flags: str, hint: str
) -> None:
    p = cli("stats", command, *plain_logs(tmp_path))
    assert p.returncode == 2 and p.stdout == "" and p.stderr.count("\n") == 1
    assert empty in p.stderr
    assert "sessions b_logs, c_logs and platforms xplorer-b, xplorer-c" in p.stderr
    assert "(b_logs/xplorer-b: 3, c_logs/xplorer-c: 3)" in p.stderr
    assert f"choose with {flags} (or `all`); these logs fit only with {hint}\n" in p.stderr


def test_one_side_given_the_error_names_the_other_sides_options(tmp_path: Path) -> None:
    p = cli("stats", "latency", *plain_logs(tmp_path), "--l3b-session", "c_logs")
    assert p.returncode == 2
    assert "latency (L3a M3): no decisions match (session_b, xplorer-b" in p.stderr
    assert "choose with --l3a-session/--l3a-platform (or `all`)" in p.stderr
    assert p.stderr.rstrip().endswith("these logs fit only with --l3a-session b_logs")


def test_no_hint_when_the_session_is_not_the_only_missing_filter(tmp_path: Path) -> None:
    p = cli("stats", "latency", *plain_logs(tmp_path), "--l3b-platform", "xplorer-b")
    assert p.returncode == 2
    assert p.stderr.rstrip().endswith("choose with --l3b-session/--l3b-platform (or `all`)")


def test_concurrent_error_names_only_its_own_option(tmp_path: Path) -> None:
    p = cli("stats", "concurrent", *plain_logs(tmp_path))
    assert p.returncode == 2
    assert "choose with --session (or `all`)" in p.stderr and "--platform" not in p.stderr


def test_report_on_plain_folders_names_the_overrides(tmp_path: Path) -> None:
    p = cli("stats", "report", *plain_logs(tmp_path), *SIDES, "--out", str(tmp_path / "r"))
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "r" / "report.md").read_text()
    assert (
        "Protocol selections (the scenario file's, overridden by --l3b-session c_logs "
        "--l3b-platform xplorer-c --l3a-session b_logs --l3a-platform xplorer-b): "
        "learning = c_logs, xplorer-c, scenario S3new, L3b_vlm; "
        "transfer = b_logs, xplorer-b."
    ) in text
    assert "## Table 10" in text and "## Table 11" in text
    assert "- concurrent: concurrent: no decisions match (session_c" in text
    assert "choose with `sasctl stats concurrent --session` (or `all`)" in text
