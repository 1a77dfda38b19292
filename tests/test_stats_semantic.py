"""How answers were found, in `stats` (schema 2.2): semantic-step answers and Steps 0-6 answers
found only after a semantic-cascade rewrite, as funnel rows (with one row per rewrite rule) and
as rates (their share, their post-arrival confirmation rate) with Clopper–Pearson intervals;
from JSONL logs and from an exported dataset alike, and absent on logs that hold neither."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from sasctl.audit.dataset import export_logs
from sasctl.audit.schema import violations
from sasctl.stats.tests import clopper_pearson
from tests.conftest import AC_LOGS, DATASET, FIXTURES, MEMORY, run_cli
from tests.stats_helpers import decision, write_log

V22 = FIXTURES / "logs" / "v2_2"
# The decision columns schema 2.2 added (extra.semantic_match, extra.semantic_rewrite).
SCHEMA_2_2_COLUMNS = frozenset(
    {"affordances_md5", "semantic_margin", "semantic_margin_required", "semantic_model_id",
     "semantic_rewrite_rules", "semantic_rewrite_text", "semantic_runner_up", "semantic_score",
     "semantic_target", "semantic_threshold"}
)  # fmt: skip
MATCH = {
    "target": "attr:seating", "score": 0.79, "runner_up": "class:restroom", "margin": 0.28,
    "threshold": 0.55, "margin_required": 0.1, "model_id": "all-MiniLM-L6-v2-onnx-int8",
    "affordances_md5": "98b658a74b6e36fe7c3f11cb5659b4ae",
}  # fmt: skip


def _confirmed(verdict: bool | None, how: str | None = None) -> dict[str, Any]:
    how = how or ("skipped" if verdict is None else "vlm")
    return {"confirmation": {"confirmation_method": how, "confirmed": verdict}}


def _semantic(text: str, node: int, verdict: bool | None, rules: list[str] | None = None,
              t: float = 2.0, how: str | None = None) -> dict[str, Any]:  # fmt: skip
    rec = decision(text, "L3a_semantic", node, timestamp=t, **_confirmed(verdict, how))
    rec["extra"].update(resolution_step=7, semantic_match=MATCH)
    if rules:
        rec["extra"]["semantic_rewrite"] = {"rules": rules, "text": "i need a seat"}
    return rec


def _rewritten(text: str, node: int, rules: list[str], verdict: bool | None,
               t: float = 3.0, method: str = "L3a_deterministic") -> dict[str, Any]:  # fmt: skip
    rec = decision(text, method, node, timestamp=t, **_confirmed(verdict))
    rec["extra"].update(resolution_step=2, semantic_rewrite={"rules": rules, "text": "lab cb202"})
    return rec


def _logs(root: Path) -> Path:
    """Two sessions of a 2.2 log: s1 with 3 semantic answers (one after a gloss) and 2
    rewrite-assisted ones, s2 with 2 and 1; confirmations true, false and none, and one
    pose-based (no verdict on the answer: the robot stopped near the node)."""
    s1 = [
        decision("go to cb204", "L3a_deterministic", 5, timestamp=1.0, **_confirmed(True)),
        _semantic("I need a seat", 15, True),
        _semantic("somewhere to sit", 15, False, t=2.5),
        _semantic("mi-e frig", 9, True, ["gloss"], t=2.7),
        _rewritten("take me to lab 202", 8, ["room_number"], True),
        _rewritten(
            "nu la toaleta barbatilor, vreau la toaleta femeilor",
            4,
            ["negation_remainder", "gloss"],
            None,
            t=3.5,
        ),
    ]
    s2 = [
        _semantic("I need a seat", 15, None),
        _semantic("I need the toilet", 0, True, t=2.2, how="pose_based"),
        _rewritten(
            "CB204 later, first the radiator", 9, ["goal_clause"], False, method="L3a_m3_preference"
        ),
        decision("go somewhere", "L3b_vlm", 9, timestamp=4.0, vlm_ms=5000.0),
    ]
    write_log(root / "s1" / "audit_1.jsonl", "xplorer-c", s1, schema="2.2")
    write_log(root / "s2" / "audit_2.jsonl", "xplorer-b", s2, schema="2.2")
    return root


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _logs(tmp_path_factory.mktemp("sem") / "logs")


def _json(*args: str) -> Any:
    r = run_cli("stats", *args, "--format", "json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _rows(funnel: Any) -> dict[str, tuple[str, int, int, int]]:
    return {
        r["label"]: (r["row_type"], r["s1"], r["s2"], r["total"])
        for r in funnel
        if r["row_type"].startswith("semantic_")
    }


def test_the_synthetic_log_is_a_valid_2_2_log(logs: Path) -> None:
    for f in sorted(logs.rglob("*.jsonl")):
        for line in f.read_text().splitlines():
            assert not violations(json.loads(line)), line
    assert run_cli("validate", str(logs)).returncode == 0


def test_the_funnel_counts_each_kind_and_each_rule(logs: Path) -> None:
    rows = _rows(_json("funnel", str(logs)))
    assert rows == {
        "answered by the semantic step (L3a_semantic)": ("semantic_step", 3, 2, 5),
        "answered by Steps 0-6 after a semantic-cascade rewrite": ("semantic_rewrite", 2, 1, 3),
        # In REWRITE_RULES order; a semantic answer after a gloss is not a Steps 0-6 one.
        "rewrite rule goal_clause": ("semantic_rewrite_rule", 0, 1, 1),
        "rewrite rule negation_remainder": ("semantic_rewrite_rule", 1, 0, 1),
        "rewrite rule room_number": ("semantic_rewrite_rule", 1, 0, 1),
        "rewrite rule gloss": ("semantic_rewrite_rule", 1, 0, 1),
    }
    shown = run_cli("stats", "funnel", str(logs))
    assert "semantic rows: how answers were found" in shown.stdout


def test_rates_give_each_share_and_confirmation_rate_an_exact_interval(logs: Path) -> None:
    got = {r["quantity"]: r for r in _json("rates", str(logs))}
    want = {
        "semantic-step answers, s1": (3, 6),
        "semantic-step answers, s2": (2, 4),
        "semantic-step answers, s1+s2": (5, 10),
        "semantic-step answers visually confirmed, s1": (2, 3),
        "semantic-step answers visually confirmed, s1+s2": (2, 3),  # s2's: none, pose-based
        "rewrite-assisted Steps 0-6 answers, s1": (2, 6),
        "rewrite-assisted Steps 0-6 answers, s2": (1, 4),
        "rewrite-assisted Steps 0-6 answers, s1+s2": (3, 10),
        "rewrite-assisted Steps 0-6 answers visually confirmed, s1": (1, 1),
        "rewrite-assisted Steps 0-6 answers visually confirmed, s2": (0, 1),
        "rewrite-assisted Steps 0-6 answers visually confirmed, s1+s2": (1, 2),
    }
    mine = {q: r for q, r in got.items() if "answers" in q}
    assert {q: (r["k"], r["n"]) for q, r in mine.items()} == want
    for (k, n), r in zip(want.values(), (mine[q] for q in want), strict=True):
        cp = clopper_pearson(k, n)
        assert (r["low"], r["high"]) == (cp.low, cp.high)
    assert got["fast path, all records, s1+s2"]["k"] == 9  # every L3a answer, semantic ones too
    fp = run_cli("stats", "fastpath", str(logs))
    assert "L3a_deterministic or L3a_semantic" in fp.stdout


def test_a_dataset_gives_what_the_logs_give(logs: Path, tmp_path: Path) -> None:
    ds = tmp_path / "ds"
    export_logs([logs], ds)
    for cmd in ("funnel", "rates", "fastpath"):
        a = run_cli("stats", cmd, str(logs), "--format", "json")
        b = run_cli("stats", cmd, str(ds), "--format", "json")
        assert a.returncode == b.returncode == 0 and a.stdout == b.stdout, cmd
    for name, src in (("logs", logs), ("ds", ds)):
        r = run_cli("stats", "report", str(src), "--out", str(tmp_path / name), "--html", "-q")
        assert r.returncode in (0, 1), r.stderr
    md = (tmp_path / "logs" / "report.md").read_text()
    assert "rewrite rule room_number" in md and "visually confirmed, s1+s2" in md
    for f in ("report.md", "report.html"):
        assert (tmp_path / "logs" / f).read_bytes() == (tmp_path / "ds" / f).read_bytes(), f


def test_the_report_links_each_new_row_to_its_records(logs: Path, tmp_path: Path) -> None:
    r = run_cli("stats", "report", str(logs), "--out", str(tmp_path), "--html", "-q")
    assert r.returncode in (0, 1), r.stderr
    page = (tmp_path / "report.html").read_text()
    # The funnel's semantic row lists its 5 records; the confirmation rate's k its 2.
    assert "answered by the semantic step (L3a_semantic): 5 records" in page
    assert "semantic_rewrite answered by Steps 0-6 after a semantic-cascade rewrite: 3" in page
    rate = "answers visually confirmed, s1+s2 post-arrival visual confirmation, k: 2 records"
    assert rate in page


def test_the_real_2_2_fixture_log() -> None:
    rows = {r["row_type"]: r["total"] for r in _json("funnel", str(V22))}
    assert rows["semantic_step"] == 2 and "semantic_rewrite" not in rows
    rates = {r["quantity"]: (r["k"], r["n"]) for r in _json("rates", str(V22))}
    assert rates["semantic-step answers, v2_2"] == (2, 5)
    # Its confirmations were skipped (no VLM): no verdict, no confirmation rate.
    assert not any("visually confirmed" in q for q in rates)


@pytest.mark.parametrize("cmd", ["discrepancies", "report"])
def test_commands_over_logs_without_scenario_decisions(cmd: str, tmp_path: Path) -> None:
    # The 2.2 fixture holds no scenario decision: no rate over 0 (a ZeroDivisionError once).
    out = ("--out", str(tmp_path / "r"), "-q") if cmd == "report" else ()
    r = run_cli("stats", cmd, str(V22), *out)
    assert r.returncode in (0, 1) and "Traceback" not in r.stderr, r.stderr
    assert not r.stderr.startswith("error:"), r.stderr


def test_logs_without_either_kind_get_no_such_row() -> None:
    funnel = _json("funnel", AC_LOGS)
    assert not any(r["row_type"].startswith("semantic_") for r in funnel)
    assert not any("answers" in r["quantity"] for r in _json("rates", AC_LOGS))


def test_m3_counts_a_confirmed_semantic_answer_as_it_counts_an_l3a_one(tmp_path: Path) -> None:
    """The same answers logged as the semantic step's or Step 2's give the same M3 record but
    for the method names (M3 reads no confirmation: confirmed or not, an answer is evidence)."""

    def m3(method: str) -> list[dict[str, Any]]:
        recs = [_semantic("I need a seat", 15, True, t=2.0 + k) for k in range(3)]
        recs.append(decision("I need a seat", "L3b_vlm", 15, timestamp=9.0, vlm_ms=4000.0))
        for rec in recs[:3]:
            if method != "L3a_semantic":
                rec["resolution_method"] = method
                rec["extra"] = {**rec["extra"], "resolution_step": 2}
                del rec["extra"]["semantic_match"]
        write_log(tmp_path / method / "s" / "audit.jsonl", "xplorer-c", recs, schema="2.2")
        r = run_cli("extract", str(tmp_path / method), "--memory", str(tmp_path / f"m-{method}"))
        assert r.returncode == 0, r.stderr
        (f,) = (tmp_path / f"m-{method}").glob("M3_*.jsonl")
        return [json.loads(line) for line in f.read_text().splitlines()]

    (sem,) = m3("L3a_semantic")
    (det,) = m3("L3a_deterministic")
    assert sem["method_distribution"] == {"L3a_semantic": 3, "L3b_vlm": 1}
    assert det["method_distribution"] == {"L3a_deterministic": 3, "L3b_vlm": 1}
    same = ("frequency", "consistency", "resolved_node_id", "ready_for_l3a_promotion")
    assert [sem[k] for k in same] == [det[k] for k in same] == [4, 1.0, 15, True]


def test_a_dataset_exported_before_the_rewrite_columns_still_reads(
    logs: Path, tmp_path: Path
) -> None:
    """Parts written before schema 2.2's columns existed (the semantic match, the rewrite) read
    them as null (as a log without the field does), beside parts that have them."""
    import polars as pl
    import pyarrow.parquet as pq

    old = tmp_path / "old"
    export_logs([DATASET / "session_a"], old)
    for part in old.glob("decisions/*/*/*.parquet"):
        table = pq.read_table(part)
        kept = table.drop_columns([c for c in table.column_names if c in SCHEMA_2_2_COLUMNS])
        pq.write_table(kept.replace_schema_metadata(table.schema.metadata), part)
    a = run_cli("stats", "funnel", str(DATASET / "session_a"), "--format", "json")
    b = run_cli("stats", "funnel", str(old), "--format", "json")
    assert a.returncode == b.returncode == 0 and a.stdout == b.stdout, b.stderr
    digests = ("--digest-dir", str(MEMORY))  # replay reads the semantic_match columns
    export_logs([DATASET / "session_a"], tmp_path / "full")
    a = run_cli("replay", str(tmp_path / "full"), *digests, "--format", "json")
    b = run_cli("replay", str(old), *digests, "--format", "json")
    assert a.returncode == b.returncode == 0 and a.stdout == b.stdout, b.stderr
    # Old and new parts together: the new parts' rewrites are counted, the old ones' are null.
    new = tmp_path / "new"
    export_logs([logs], new)
    both = _rows(_json("funnel", str(old), str(new)))
    assert both[next(k for k in both if k.startswith("answered by Steps"))][3] == 3
    assert (
        pl.read_parquet_schema(next(old.glob("decisions/*/*/*.parquet"))).get(
            "semantic_rewrite_rules"
        )
        is None
    )
