"""Stats at fleet scale: the grouped sweep, the column-wise classifier and the summarising
figures give what the per-decision definitions give (the paper's data is covered by goldens)."""

from __future__ import annotations

import math
import random
import warnings
from dataclasses import replace
from functools import cache
from pathlib import Path

import polars as pl
import pytest

from bench.synth import write_synthetic_logs
from sasctl.digest.load import load_digest
from sasctl.env import Promotion, default_env
from sasctl.extract.m3 import extract_m3
from sasctl.replay.inputs import digests_by_md5, logged_input
from sasctl.resolve.resolver import Resolver
from sasctl.stats import figures, tables
from sasctl.stats.data import Analysis, analyse
from sasctl.stats.scenarios import FAST_PATH_METHODS, classify_frame, load_scenarios
from sasctl.stats.sensitivity import CONSISTENCIES, FREQUENCIES, THRESHOLDS, sensitivity
from sasctl.stats.sensitivity import _entries as entries
from sasctl.stats.tests import shapiro_wilk
from tests.conftest import MEMORY
from tests.stats_helpers import dataset_results


@cache
def fleet(root: Path) -> Analysis:
    for i, group in enumerate(("session_a", "session_b")):
        write_synthetic_logs(root / group / "audits", 150, seed=40 + i, files=3)
    return analyse([root])


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> Analysis:
    return fleet(tmp_path_factory.mktemp("fleet"))


def _reference_row(rows: list[dict[str, object]], answer: dict[int, tuple[str, int | None]],
                   threshold: float) -> tuple[int, ...]:  # fmt: skip
    """The sweep's counts as the per-decision definition states them."""
    fast = subset_fast = different = esc = gained = 0
    for i, r in enumerate(rows):
        method, node = answer[i]
        is_fast, was_fast = method in FAST_PATH_METHODS, r["resolution_method"] in FAST_PATH_METHODS
        fast += is_fast
        subset_fast += is_fast and r["scenario"] is not None
        different += is_fast and node != r["node_id"]
        esc += was_fast and not is_fast
        gained += is_fast and not was_fast
    return fast, subset_fast, different, esc, gained


def _counts(row: object) -> tuple[int, ...]:
    return tuple(
        getattr(row, k)
        for k in (
            "fast",
            "subset_fast",
            "different_node",
            "escalated_from_l3a",
            "resolved_from_l3b",
        )
    )


def test_grouped_sweep_equals_resolving_every_decision(synthetic: Analysis) -> None:
    a = synthetic
    s = sensitivity(a, MEMORY)
    rows = list(a.decisions.sort("file", "line").collect().iter_rows(named=True))
    inputs = [logged_input(r) for r in rows]  # with the logged yaw: the resolver must ignore it
    assert len({i.pose for i in inputs}) > 100  # every decision its own pose
    found = digests_by_md5(MEMORY)
    loaded = {md5: load_digest(found[md5]) for md5 in {i.digest for i in inputs} if md5}
    for t, got in zip(THRESHOLDS, s.thresholds, strict=True):
        resolvers = {None: Resolver(a.env, (), t)} | {
            md5: Resolver.from_digest(a.env, d, t) for md5, d in loaded.items()
        }
        answer = {}
        for k, inp in enumerate(inputs):
            r = resolvers[inp.digest].with_objects(inp.objects).resolve(inp.instruction, inp.pose)
            answer[k] = (r.method, r.node_id)
        assert _counts(got) == _reference_row(rows, answer, t), t
        assert got.n == len(rows)
    frame = a.decisions
    promo = iter(s.promotion)
    for f in FREQUENCIES:
        for c in CONSISTENCIES:
            got = next(promo)
            crit = Promotion(min_frequency=f, min_consistency=c, min_l3b=1)
            resolver = Resolver(a.env, entries(extract_m3(frame, crit)), 0.6)
            answer = {}
            for k, inp in enumerate(inputs):
                r = resolver.with_objects(inp.objects).resolve(inp.instruction, inp.pose)
                answer[k] = (r.method, r.node_id)
            assert _counts(got) == _reference_row(rows, answer, 0.6), (f, c)


def test_closest_plant_is_resolved_per_start_position(synthetic: Analysis) -> None:
    # The synthetic starts are four positions: Step 6 answers differ between them.
    plants = synthetic.decisions.filter(pl.col("scenario") == "S5").collect()
    assert plants["expected_node"].n_unique() > 1
    resolver = Resolver(synthetic.env)
    r = resolver.resolve("Take me to the closest plant", None)
    assert r.wanted_pose
    assert not resolver.resolve("go to cb204", None).wanted_pose


def _nearest(env_pois: list[object], cls: str, x: float | None, y: float | None) -> int | None:
    if x is None or y is None:
        return None
    pois = [p for p in env_pois if p.class_name == cls]  # type: ignore[attr-defined]
    best = min(pois, key=lambda p: ((p.x - x) ** 2 + (p.y - y) ** 2, p.obj_id))  # type: ignore[attr-defined]
    return int(best.nearest_node_id)  # type: ignore[attr-defined]


def test_column_classifier_equals_the_per_row_definition() -> None:
    env, scen = default_env(), load_scenarios()
    plants = [p for p in env.pois if p.class_name == "potted plant"]
    rng = random.Random(3)
    pts: list[tuple[float | None, float | None]] = [(None, 1.0), (1.0, None), (None, None)]
    pts += [(rng.uniform(-2, 12), rng.uniform(-2, 8)) for _ in range(300)]
    # Midpoints of two plants: equally far from both, the smaller obj_id wins.
    pts += [((p.x + q.x) / 2, (p.y + q.y) / 2) for p in plants for q in plants if p != q]
    texts = [
        "Take me to the closest plant",
        "go to a place to take a short break for personal needs",
        "go to lab_cb204",
        "go to cb204",
        None,
    ]
    rows = [(t, x, y) for t in texts for x, y in pts]
    d = pl.DataFrame(
        {
            "instruction": [t for t, _, _ in rows],
            "start_x": [x for _, x, _ in rows],
            "start_y": [y for _, _, y in rows],
            "node_id": [19] * len(rows),
            "resolution_method": ["L3a_deterministic"] * len(rows),
            "allowed": [True] * len(rows),
        },
        schema_overrides={"start_x": pl.Float64, "start_y": pl.Float64},
    )
    got = classify_frame(d, scen, env)
    by_id = {s.id: s for s in scen.scenarios}
    for (t, x, y), sid, cat, node in zip(
        rows, got["scenario"], got["category"], got["expected_node"], strict=True
    ):
        want = scen.classify(t)
        assert sid == want
        s = by_id.get(want) if want else None
        assert cat == (s.category if s else None)
        if s is None:
            assert node is None
        elif s.expected_node is not None:
            assert node == s.expected_node
        else:
            assert node == _nearest(list(env.pois), s.expected_nearest_class or "", x, y)


def _fleet_learning(le: tables.Learning, copies: int) -> tables.Learning:
    """Table 10's decisions repeated `copies` times, as `tables.learning` would return them."""
    many = le.rows * copies
    trace = pl.DataFrame(
        {
            "vlm_ms": [r.vlm_ms for r in many],
            "correct": [r.correct for r in many],
            "node_id": [r.node_id for r in many],
        }
    )
    listed = many[: tables.LISTED] + many[-tables.LISTED :]
    return replace(le, rows=listed, n=len(many), bins=tables.learning_bins(trace, le.dominant_node))


def test_fig8_bins_a_fleet_and_says_so(tmp_path: Path) -> None:
    le = dataset_results().learning
    assert le is not None and figures.learning_bin(le) == 1  # the paper's 7 decisions: bars
    big = _fleet_learning(le, figures.MAX_BARS * 3)
    n = big.n
    size = figures.learning_bin(big)
    assert size == math.ceil(n / figures.MAX_BARS) and size > 1
    assert [b.last for b in big.bins][-1] == n and big.bins[0].first == 1
    # A bin's numbers are those of its decisions (the first bin: decisions 1..size).
    first = (le.rows * size)[:size]
    assert big.bins[0].vlm_s == pytest.approx(sum(r.vlm_ms or 0 for r in first) / size / 1000)
    assert big.bins[0].share == sum(r.correct for r in first) / size
    fig = figures.learning_figure(big)
    bars = [p for p in fig.axes[0].patches]
    assert len(bars) == 2 * math.ceil(n / size) <= 2 * figures.MAX_BARS
    assert f"per {size:,} decisions" in fig.axes[0].get_ylabel()
    assert "bins of" in figures._bin_note(big) and figures._bin_note(le) == ""
    huge = _fleet_learning(le, figures.MAX_BARS * 30)
    assert len(figures.learning_figure(huge).axes[0].patches) <= 2 * figures.MAX_BARS
    svg = figures.save(fig, tmp_path, "fig8", "c").files[1].read_text()
    assert "(share of bin)" in svg


def test_strip_points_are_all_values_or_evenly_spaced_order_statistics() -> None:
    few = [3.0, 1.0, 2.0]
    assert figures.shown(few) == few
    many = [float(v) for v in random.Random(1).sample(range(100_000), 10_000)]
    pts = figures.shown(many)
    assert len(pts) == figures.MAX_POINTS
    assert pts[0] == min(many) and pts[-1] == max(many) and pts == sorted(pts)
    assert figures._points_note([10, 20]) == ""
    assert str(figures.MAX_POINTS) in figures._points_note([10, 10_000])


def test_shapiro_on_a_fleet_sample_warns_nothing_and_says_p_is_approximate() -> None:
    rng = random.Random(2)
    values = [rng.gauss(0, 1) for _ in range(6_000)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sw = shapiro_wilk(values)
    from sasctl.stats.tables import _normality

    assert "p approximate" in _normality(sw)
    assert "approximate" not in _normality(shapiro_wilk(values[:50]))


def test_the_benchmark_baseline_counts_what_sasctl_counts(tmp_path: Path) -> None:
    from bench import baseline_stats
    from sasctl.stats.results import compute

    for i, group in enumerate(("session_a", "session_b")):
        write_synthetic_logs(tmp_path / group / "audits", 150, seed=40 + i, files=3)
    ours = compute(analyse([tmp_path]))
    base = baseline_stats.classify(baseline_stats.read(tmp_path))
    tabs, _ = baseline_stats.tables(base)
    got = {(s, p): n for s, p, n in tabs["funnel"].iter_rows() if s is not None}
    sessions = ours.funnel.sessions
    want = {
        (r.label, sessions[k]): n
        for r in ours.funnel.rows
        if r.row_type == "scenario_classified"
        for k, n in enumerate(r.counts)
        if n
    }
    assert got == want
    assert ours.transfer is not None
    per = {x.scenario: (x.n, x.correct, x.nav_success) for x in ours.transfer.rows if x.scenario}
    assert per == {s: (n, c, d) for s, n, c, _, _, d in tabs["transfer"].iter_rows()}
