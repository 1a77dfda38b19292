"""The sensitivity sweep: the real resolver and extractor under swept thresholds and criteria."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import orjson
import pytest

from sasctl.errors import UsageError
from sasctl.stats import tables
from sasctl.stats.data import analyse
from sasctl.stats.sensitivity import Sensitivity, sensitivity
from sasctl.views.stats import sensitivity_json, sensitivity_views
from tests.conftest import AC_LOGS, MEMORY
from tests.stats_helpers import cli, dataset_analysis, decision, write_log


@cache
def swept() -> Sensitivity:
    return sensitivity(dataset_analysis(), MEMORY)


def test_baseline_reproduces_the_logged_fast_path() -> None:
    b = swept().baseline
    assert (b.threshold, b.fast, b.n, b.subset_fast, b.subset_n) == (0.6, 155, 165, 74, 82)
    # The five v4.7.4 "closest plant" decisions used live YOLO detections the logs lack.
    assert (b.different_node, b.escalated_from_l3a, b.resolved_from_l3b) == (5, 0, 0)
    assert sorted(v.rsplit("/", 1)[-1] for v in swept().digests.values()) == [
        "memory_digest_97241265.json",
        "memory_digest_a18b610f.json",
    ]


def test_threshold_sweep_only_the_typo_falls_below_0_9() -> None:
    rows = {r.threshold: r for r in swept().thresholds}
    assert sorted(rows) == [round(0.3 + 0.05 * i, 2) for i in range(13)]
    assert all(rows[t].fast == 155 for t in rows if t < 0.9)
    # "something sto stop the fire" (session C) scores below 0.9 against the stored example.
    assert (rows[0.9].fast, rows[0.9].escalated_from_l3a) == (154, 1)


def test_promotion_sweep_from_the_public_logs_alone() -> None:
    cell = {(r.min_frequency, r.min_consistency): r for r in swept().promotion}
    assert len(cell) == 60
    policy = cell[(3, 0.8)]
    # Only S3new is promoted from these logs (10 resolutions, 9 to node 9): S1/S2/S3old escalate.
    assert (policy.promotions, policy.fast, policy.escalated_from_l3a) == (1, 116, 46)
    assert policy.resolved_from_l3b == 7 and policy.different_node == 6
    # Frequency 2 also promotes "farthest plant" (2 L3b decisions to node 21).
    assert (cell[(2, 0.8)].promotions, cell[(2, 0.8)].resolved_from_l3b) == (2, 9)
    # Consistency 1.0 rejects S3new (0.9).
    assert cell[(3, 1.0)].promotions == 0 and cell[(3, 1.0)].fast == 106
    assert {e.node_id for e in swept().not_rederived} == {0, 4, 8, 14}


def test_nothing_re_resolvable_is_a_usage_error_exit_2(tmp_path: Path) -> None:
    write_log(tmp_path / "logs" / "a.jsonl", "xplorer-b",
              [decision("go to lab_cb204", "L3a_deterministic", 5)])  # fmt: skip
    (tmp_path / "digests").mkdir()
    with pytest.raises(UsageError) as err:
        sensitivity(analyse([tmp_path / "logs"]), tmp_path / "digests")
    assert str(err.value) == (
        "sensitivity: 1 of 1 decisions cannot be re-resolved: their startups loaded digest(s) "
        f"97241265217eb4b08e26fb718eb21f40, not found under {tmp_path / 'digests'}; "
        "point --digest-dir at the directory holding them"
    )
    p = cli(
        "stats", "sensitivity", str(tmp_path / "logs"), "--digest-dir", str(tmp_path / "digests")
    )
    assert p.returncode == 2 and p.stdout == "" and p.stderr.count("\n") == 1
    assert p.stderr.startswith("error: sensitivity: 1 of 1 decisions cannot be")


def test_skipped_decisions_are_one_loud_stderr_line(tmp_path: Path) -> None:
    # The public logs with no digest at hand: only the 2 startups without memory re-resolve.
    p = cli("stats", "sensitivity", AC_LOGS, "--digest-dir", str(tmp_path), "-f", "json")
    assert p.returncode == 0, p.stderr
    assert p.stderr == (
        "warning: sensitivity: 163 of 165 decisions cannot be re-resolved: their startups "
        "loaded digest(s) 97241265217eb4b08e26fb718eb21f40, a18b610f06e9ded2e89f7d64bfc6357c, "
        f"not found under {tmp_path}; the sweep covers only the other 2\n"
    )
    doc = orjson.loads(p.stdout)
    assert doc["baseline"]["n"] == 2 and len(doc["skipped"]) == 163
    assert "is not in the digest directory" in doc["skipped"][0]
    assert swept().warning is None  # every digest of the public logs is in memory/


def test_cli_json_and_errors(tmp_path: Path) -> None:
    ran = cli("stats", "sensitivity", AC_LOGS, "--digest-dir", str(MEMORY), "--format",
              "json", "--out", str(tmp_path))  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    doc = orjson.loads(ran.stdout)
    assert {"baseline", "thresholds", "promotion", "policy", "digests", "skipped"} <= doc.keys()
    assert doc["baseline"]["rate"] == pytest.approx(155 / 165)
    assert (tmp_path / "fig_sensitivity.png").stat().st_size > 0
    assert (tmp_path / "fig_sensitivity.svg").stat().st_size > 0
    bad = cli("stats", "sensitivity", AC_LOGS, "--digest-dir", str(tmp_path / "no"))
    assert bad.returncode == 2 and "--digest-dir needs a directory" in bad.stderr


def test_the_skipped_list_holds_the_first_and_last_listed(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    whole = sensitivity(dataset_analysis(), tmp_path)
    assert whole.n_skipped == len(whole.skipped) == 163 and whole.skipped_not_listed == 0
    monkeypatch.setattr(tables, "LISTED", 5)
    s = sensitivity(dataset_analysis(), tmp_path)
    assert s.n_skipped == 163 and s.skipped_not_listed == 153
    assert s.skipped == whole.skipped[:5] + whole.skipped[-5:]
    assert s.warning == whole.warning  # counted over all of them
    doc = sensitivity_json(s)
    assert len(doc["skipped"]) == 10 and doc["skipped_not_listed"] == 153
    assert "skipped_not_listed" not in sensitivity_json(whole)
    notes = sensitivity_views(s)[0].notes
    assert (
        "163 decisions not re-resolved (digest not found); the first and the last 5 listed" in notes
    )
