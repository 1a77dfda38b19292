"""The paper's numbers (issue 5, item 3) come back from the public logs."""

from __future__ import annotations

import pytest

from sasctl.stats.discrepancies import AGREES, DIFFERS, discrepancies
from tests.stats_helpers import dataset_results


def test_transfer_accuracy_33_of_33_with_clopper_pearson_interval() -> None:
    cp = dataset_results().tests.cp  # type: ignore[union-attr]
    assert cp is not None
    assert (cp.k, cp.n) == (33, 33)
    assert (round(cp.low, 3), round(cp.high, 3)) == (0.894, 1.000)


def test_m3_resolve_time_on_xplorer_b() -> None:
    lat = dataset_results().latency
    assert lat is not None
    s = lat.l3a.stats
    assert s.n == 33
    assert round(s.mean, 3) == 0.065
    assert (round(s.min, 3), round(s.max, 3)) == (0.047, 0.089)
    assert round(s.sd, 3) == 0.010  # Fig. 10 (sample SD)
    assert round(s.sd_population, 3) == 0.009  # Table 11 "All M3" (population SD)


def test_the_seven_vlm_times_of_table_10() -> None:
    le = dataset_results().learning
    assert le is not None
    assert [round(r.vlm_ms or 0) for r in le.rows] == [8552, 8203, 8935, 2566, 7921, 5317, 5634]
    assert [r.node_id for r in le.rows] == [9, 9, 9, 9, 15, 9, 9]
    assert [r.nav_outcome for r in le.rows].count("missed") == 1
    assert le.correct == 6 and round(le.consistency, 2) == 0.86
    # Which records: all seven ran under v4.7.4 startups, none under v4.8.
    assert le.versions == ("v4.7.4",)


def test_vlm_sd_conventions_2148_and_2320() -> None:
    le = dataset_results().learning
    assert le is not None
    assert round(le.vlm_ms.mean) == 6733
    assert round(le.vlm_ms.sd_population) == 2148  # Table 10: divide by n
    assert round(le.vlm_ms.sd) == 2320  # Fig. 10: divide by n - 1


def test_mann_whitney_u_231_p_2_12e_5_asymptotic_with_continuity() -> None:
    m = dataset_results().tests.mwu  # type: ignore[union-attr]
    assert m is not None
    assert m.u == 231 == m.u_max
    assert m.method == "asymptotic" and m.continuity and m.alternative == "greater"
    assert m.p == pytest.approx(2.12e-5, abs=0.005e-5)


def test_cohen_d_7_30_with_pooled_sample_sd() -> None:
    d = dataset_results().tests.d  # type: ignore[union-attr]
    assert d is not None
    assert d.convention == "pooled_sample"
    assert round(d.d, 2) == 7.30


def test_shapiro_wilk_values() -> None:
    pt = dataset_results().tests
    assert pt is not None and pt.sw_m3 and pt.sw_det and pt.sw_vlm
    assert (pt.sw_m3.n, round(pt.sw_m3.w, 3), round(pt.sw_m3.p, 3)) == (33, 0.977, 0.683)
    assert (pt.sw_det.n, round(pt.sw_det.w, 3), round(pt.sw_det.p, 3)) == (8, 0.809, 0.036)
    assert (pt.sw_vlm.n, round(pt.sw_vlm.w, 3), round(pt.sw_vlm.p, 3)) == (7, 0.873, 0.198)


def test_fisher_p_0_563() -> None:
    f = dataset_results().tests.fisher  # type: ignore[union-attr]
    assert f is not None
    assert f.table == ((28, 5), (8, 0))
    assert round(f.p, 3) == 0.563


def test_deterministic_vs_m3_mann_whitney_254() -> None:
    m = dataset_results().tests.mwu_det  # type: ignore[union-attr]
    assert m is not None
    assert m.u == 254 and m.p < 0.001


def test_speedup_102923() -> None:
    lat = dataset_results().latency
    assert lat is not None
    assert round(lat.speedup) == 102923


def test_table_11_rows() -> None:
    tr = dataset_results().transfer
    assert tr is not None
    got = {
        (r.scenario or r.category): (r.n, r.node_id, r.correct, round(r.resolve_ms.mean, 3),
                                     r.nav_success)
        for r in tr.rows
    }  # fmt: skip
    assert got["S1"] == (14, 0, 14, 0.063, 10)
    assert got["S2"] == (10, 8, 10, 0.070, 10)
    assert got["S3old"] == (6, 14, 6, 0.066, 5)
    assert got["S3new"] == (3, 9, 3, 0.060, 3)
    assert got["S4"] == (5, 5, 5, 0.101, 5)
    assert got["S5"] == (3, 19, 3, 0.400, 3)
    assert got["All M3"][0::2] == (33, 33, 28)
    assert got["All deterministic"][0::2] == (8, 8, 8)
    assert got["Total"][0::2] == (41, 41, 36)
    assert tr.xy_missed is not None and tr.xy_complete is not None
    assert round(tr.xy_missed.median, 2) == 3.77 and round(tr.xy_missed.mean, 2) == 3.97
    assert round(tr.xy_complete.mean, 2) == 0.30


def test_fast_path_denominators() -> None:
    rows = {(r.population, r.session): (r.fast, r.n) for r in dataset_results().fastpath.rows}
    assert rows[("all records", "session_a")] == (75, 85)
    assert rows[("all records", "session_a+session_b+session_c")] == (155, 165)
    assert rows[("scenario subset", "session_a+session_b+session_c")] == (74, 82)
    assert rows[("scenario subset", "session_b")] == (41, 41)


def test_concurrent_pairs() -> None:
    c = dataset_results().concurrent
    assert c is not None
    got = {p.label: {h.platform: (h.node_id, h.nav_outcome) for h in p.decisions} for p in c.pairs}
    assert got == {
        "1": {"xplorer-b": (8, "mission_complete"), "xplorer-c": (0, "mission_complete")},
        "2": {"xplorer-b": (22, "mission_complete"), "xplorer-c": (5, "mission_complete")},
    }
    assert c.digests == ("97241265217eb4b08e26fb718eb21f40",) and c.single_platform_files


def test_discrepancy_list_names_each_known_difference() -> None:
    checks = {c.id: c for c in discrepancies(dataset_results())}
    differs = {k for k, c in checks.items() if c.status == DIFFERS}
    assert differs == {
        "s3new_version",
        "s3new_frequency",
        "table8_session_a",
        "fast_path",
        "semantic_accuracy",
        "s5_node",
        "table11_S2",
        "table11_S4",
        "table11_All_deterministic",
        "xy_error",
        # the summary claims of issue 14, computed from the logs
        "sub_0_1_ms",
        "c2_exceeding",
        "c2_s3new_speedup",
        "l3b_2_9_s",
    }
    assert checks["sub_0_1_ms"].logs.startswith("53/82 ")
    assert checks["c2_exceeding"].logs == "102,923×"
    assert checks["c2_s3new_speedup"].logs == "0.060 ms, 112,503×"
    assert checks["l3b_2_9_s"].explanation == "2 of 10 L3b calls fall outside: 10.1 s, 10.9 s."
    for key in ("clopper_pearson", "mann_whitney", "cohen_d", "fisher", "table10_sd", "concurrent"):
        assert checks[key].status == AGREES
    assert "population SD" in checks["table10_sd"].explanation
    assert "sample SD" in checks["table10_sd"].explanation
    assert "continuity correction" in checks["mann_whitney"].explanation
    assert "n−1 weights" in checks["cohen_d"].explanation
    assert "S2, S5 differ" in checks["table8_session_a"].explanation
    assert "median" in checks["xy_error"].explanation
    assert checks["s3new_version"].logs == "v4.7.4×7"
