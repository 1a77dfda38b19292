"""The simulated robot against the real logs: the same goals from the same start poses give
nav times, xy errors, odometry and misses distributed like sessions A–C."""

from __future__ import annotations

import shutil
import statistics
from pathlib import Path

import orjson
import polars as pl
import pytest
from scipy import stats

from sasctl.audit import read_logs
from sasctl.env import Pose, default_env, euclidean, load_env
from sasctl.navigate.backends.sim import PROFILES, SimRobot, profile_for
from sasctl.navigate.clock import SimClock
from sasctl.navigate.interrupts import Abandon
from tests.conftest import DATASET

ENV = default_env()
REPEATS = 6  # simulated runs per logged (start pose, goal) pair


def _real() -> pl.DataFrame:
    d = read_logs([DATASET]).decisions
    return d.filter(pl.col("nav_outcome").is_in(["mission_complete", "missed"]))


REAL = _real()


def _replay(platform: str | None, outcome: str, miss_prob: float) -> list[dict[str, float]]:
    """Drive the sim from every logged start pose to the logged goal, REPEATS times each."""
    rows = REAL.filter(pl.col("nav_outcome") == outcome)
    if platform:
        rows = rows.filter(pl.col("platform_id") == platform)
    prof = profile_for(platform or "")
    out = []
    for i, r in enumerate(rows.iter_rows(named=True)):
        for k in range(REPEATS):
            start = Pose(r["start_x"], r["start_y"], r["start_yaw"])
            bot = SimRobot(ENV, seed=1000 * i + k, miss_prob=miss_prob, profile=prof, start=start)
            res = bot.navigate(r["node_id"])
            if res.outcome != outcome or res.nav_total_s == 0:
                continue
            out.append(
                {
                    "t": res.nav_total_s,
                    "err": res.xy_error_m,
                    "odo": res.distance_traveled_m,
                }
            )
    return out


@pytest.mark.parametrize("platform", ["xplorer-b", "xplorer-c"])
def test_successful_runs_have_the_real_shape(platform: str) -> None:
    real = REAL.filter(
        (pl.col("platform_id") == platform)
        & (pl.col("nav_outcome") == "mission_complete")
        & (pl.col("nav_total_s") > 0)
    )
    sim = _replay(platform, "mission_complete", 0.0)
    assert len(sim) == REPEATS * len(real)
    real_err = real["xy_error_m"].to_list()
    sim_err = [s["err"] for s in sim]
    assert statistics.mean(sim_err) == pytest.approx(statistics.mean(real_err), abs=0.02)
    assert statistics.stdev(sim_err) == pytest.approx(statistics.stdev(real_err), rel=0.35)
    real_t = real["nav_total_s"].to_list()
    sim_t = [s["t"] for s in sim]
    assert statistics.mean(sim_t) == pytest.approx(statistics.mean(real_t), rel=0.1)
    assert stats.ks_2samp(real_t, sim_t).pvalue > 0.05
    real_odo = real["distance_traveled_m"].to_list()
    sim_odo = [s["odo"] for s in sim]
    assert statistics.median(sim_odo) == pytest.approx(statistics.median(real_odo), rel=0.1)


def test_pooled_profile_matches_all_successful_runs() -> None:
    real = REAL.filter((pl.col("nav_outcome") == "mission_complete") & (pl.col("nav_total_s") > 0))
    sim = _replay(None, "mission_complete", 0.0)
    assert statistics.mean(s["err"] for s in sim) == pytest.approx(
        real["xy_error_m"].mean(), abs=0.02
    )
    assert stats.ks_2samp(real["nav_total_s"].to_list(), [s["t"] for s in sim]).pvalue > 0.05


def test_missed_runs_end_metres_short_like_the_real_misses() -> None:
    real = REAL.filter(pl.col("nav_outcome") == "missed")
    sim = _replay(None, "missed", 1.0)
    assert len(sim) == REPEATS * len(real) == 48
    real_err = real["xy_error_m"].mean()
    assert 3.5 < real_err < 4.5  # the paper's "misses ≈ 3.8 m"
    assert statistics.mean(s["err"] for s in sim) == pytest.approx(real_err, abs=0.75)
    assert statistics.mean(s["t"] for s in sim) == pytest.approx(
        real["nav_total_s"].mean(), abs=5.0
    )
    success = _replay(None, "mission_complete", 0.0)
    assert max(s["err"] for s in success) < 0.6 < min(s["err"] for s in sim)


def test_profiles_were_measured_from_these_logs() -> None:
    for platform in ("xplorer-b", "xplorer-c"):
        rows = REAL.filter(pl.col("platform_id") == platform)
        done = rows.filter(pl.col("nav_outcome") == "mission_complete")
        missed = rows.filter(pl.col("nav_outcome") == "missed")
        prof = PROFILES[platform]
        assert prof.miss_prob == pytest.approx(len(missed) / len(rows), abs=0.001)
        assert prof.error_mean_m == pytest.approx(done["xy_error_m"].mean(), abs=0.001)
        assert prof.error_sd_m == pytest.approx(done["xy_error_m"].std(), abs=0.001)
    assert profile_for("robot-z") is PROFILES["default"]


def test_miss_rate_follows_miss_prob() -> None:
    bot = SimRobot(ENV, seed=3, miss_prob=0.25)
    outcomes = [bot.navigate(goal).outcome for goal in [5, 21, 0, 14] * 250]
    assert outcomes.count("missed") / len(outcomes) == pytest.approx(0.25, abs=0.04)
    never = SimRobot(ENV, seed=3, miss_prob=0.0)
    assert {never.navigate(g).outcome for g in [5, 21, 0, 14] * 25} == {"mission_complete"}


def test_seeded_and_deterministic() -> None:
    def trace(seed: int) -> list[tuple[str, float, float]]:
        bot = SimRobot(ENV, seed=seed, miss_prob=0.3)
        return [
            (r.outcome, r.nav_total_s, r.xy_error_m)
            for r in (bot.navigate(g) for g in (5, 21, 0, 9, 14, 5))
        ]

    assert trace(11) == trace(11)
    assert trace(11) != trace(12)


def test_route_follows_the_graph_and_time_scales_with_it() -> None:
    bot = SimRobot(ENV, seed=1, miss_prob=0.0)
    res = bot.navigate(5)  # from the origin: toilet_m -> hall_entry -> junction_w2 -> ...
    assert res.extra["route"][0] == 0 and res.extra["route"][-1] == 5
    _, length = ENV.shortest_path(0, 5)
    assert res.nav_total_s >= (length + 0.5) / ENV.policy.linear_max_ms
    assert res.xy_error_m < 0.5
    assert bot.pose() == res.end_pose


def test_already_at_the_goal_does_not_move() -> None:
    bot = SimRobot(ENV, seed=1, start=Pose(2.3, 4.8, 0.0))
    res = bot.navigate(5)
    assert res.outcome == "mission_complete"
    assert res.nav_total_s == 0.0 and res.distance_traveled_m == 0.0
    assert res.xy_error_m == pytest.approx(0.1)


def test_unreachable_goal_is_a_fallback_miss_without_motion(tmp_path: Path) -> None:
    env_dir = tmp_path / "env"
    shutil.copytree(ENV.files.graph.parent, env_dir)
    graph = orjson.loads((env_dir / "route_graph.geojson").read_bytes())
    graph["features"].append(
        {
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [20.0, 20.0]},
            "properties": {"id": 50, "name": "island"},
        }
    )
    (env_dir / "route_graph.geojson").write_bytes(orjson.dumps(graph))
    env = load_env(env_dir)
    bot = SimRobot(env, seed=2)
    res = bot.navigate(50)
    assert res.outcome == "fallback_missed"
    assert res.distance_traveled_m == 0.0 and res.end_pose == res.start_pose
    assert 6.0 < res.nav_total_s < 9.0  # the logged fallbacks took 7.5-8.8 s
    assert res.xy_error_m == pytest.approx(euclidean(0, 0, 20, 20))


class _RecordingClock(SimClock):
    def __init__(self, interrupt_after: float | None = None) -> None:
        super().__init__(start=0.0)
        self.sleeps: list[float] = []
        self.interrupt_after = interrupt_after

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        if self.interrupt_after is not None:
            super().sleep(seconds * self.interrupt_after)
            raise Abandon()
        super().sleep(seconds)


def test_navigation_time_goes_through_the_clock() -> None:
    clock = _RecordingClock()
    bot = SimRobot(ENV, seed=4, miss_prob=0.0, clock=clock)
    t0 = clock.now()
    res = bot.navigate(21)
    assert clock.sleeps == [pytest.approx(res.nav_total_s, abs=0.01)]
    assert clock.now() - t0 == pytest.approx(res.nav_total_s, abs=0.05)


def test_interrupted_navigation_stops_part_way() -> None:
    clock = _RecordingClock(interrupt_after=0.5)
    bot = SimRobot(ENV, seed=4, miss_prob=0.0, clock=clock)
    with pytest.raises(Abandon):
        bot.navigate(21)  # plant_1, about 8 m along the corridor
    p = bot.pose()
    goal = ENV.nodes[21]
    assert euclidean(p.x, p.y, 0.0, 0.0) > 1.0
    assert euclidean(p.x, p.y, goal.x, goal.y) > 1.0


def test_bad_miss_probability_is_refused() -> None:
    with pytest.raises(ValueError, match=r"miss probability 1\.5"):
        SimRobot(ENV, miss_prob=1.5)
