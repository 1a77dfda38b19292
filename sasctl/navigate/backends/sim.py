"""The simulated robot (the default backend): route-graph driving with real-log-shaped noise.

A goal is driven along the shortest route-graph path (from the pose to its nearest node, then
node to node) at the policy's linear speed scaled by the share of it the real robots achieved,
plus a per-goal planning overhead. Arrival carries seeded localisation error; with probability
`miss_prob` the run is missed: the robot gives up part-way along the path, as the AMCL misses
of sessions A–C did. An unreachable goal is a `fallback_missed` without motion, as the logged
ComputeRoute failures were. The constants of each `SimProfile` were measured from the decision
frame of sessions A–C (`tests/test_run_sim.py` recomputes them from the logs and compares the
simulated distributions against the real ones).
"""

from __future__ import annotations

import itertools
import math
import random
from dataclasses import dataclass

from sasctl.audit.record import Outcome
from sasctl.env import Environment, Pose, euclidean
from sasctl.errors import EnvError
from sasctl.navigate.clock import Clock, SimClock
from sasctl.navigate.types import NavResult


@dataclass(frozen=True, slots=True)
class SimProfile:
    """How one platform drove in the real logs (successful and missed runs)."""

    name: str
    planning_s: float  # fixed time per goal: route computation, initial turn, settling
    speed_factor: float  # achieved mean speed as a share of policy linear_max_ms
    time_sd_s: float  # residual SD of nav_total_s around the linear fit
    error_mean_m: float  # xy error at a successful arrival
    error_sd_m: float
    odometry_ratio: float  # distance_traveled_m / route length on successful runs
    odometry_sd: float
    miss_prob: float  # missed / (missed + mission_complete)
    miss_share: tuple[float, float]  # share of the route driven before a miss, uniform range
    miss_time_mean_s: float
    miss_time_sd_s: float
    goal_tolerance_m: float = 0.35  # already this close: no motion (largest logged: 0.337 m)
    fallback_time_s: float = 7.6  # a failed ComputeRoute + NavigateToPose fallback
    yaw_sd_rad: float = 0.05


# Least-squares fits over sessions A-C; nav_total_s = planning_s + L / (v_max * speed_factor).
# fmt: off
PROFILES: dict[str, SimProfile] = {
    "default": SimProfile(
        "pooled sessions A-C", 8.41, 0.442, 8.04, 0.243, 0.069, 0.937, 0.052,
        0.053, (0.0, 0.45), 35.5, 9.3,
    ),
    "xplorer-b": SimProfile(
        "xplorer-b, sessions B-C", 9.42, 0.536, 6.45, 0.300, 0.043, 0.929, 0.044,
        0.064, (0.15, 0.33), 35.2, 0.9,
    ),
    "xplorer-c": SimProfile(
        "xplorer-c, sessions A and C", 12.02, 0.421, 6.56, 0.184, 0.032, 0.943, 0.073,
        0.041, (0.0, 0.45), 36.1, 17.3,
    ),
}
# fmt: on


def profile_for(platform_id: str) -> SimProfile:
    """The measured profile of a known platform, else the pooled one."""
    return PROFILES.get(platform_id, PROFILES["default"])


def _along(points: list[tuple[float, float]], dist: float) -> tuple[float, float, float]:
    """The point `dist` metres along a polyline, with the heading of its segment."""
    heading = 0.0
    for (ax, ay), (bx, by) in itertools.pairwise(points):
        seg = euclidean(ax, ay, bx, by)
        if seg == 0:
            continue
        heading = math.atan2(by - ay, bx - ax)
        if dist <= seg:
            t = dist / seg
            return ax + t * (bx - ax), ay + t * (by - ay), heading
        dist -= seg
    x, y = points[-1]
    return x, y, heading


def _length(points: list[tuple[float, float]]) -> float:
    return sum(euclidean(*a, *b) for a, b in itertools.pairwise(points))


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


@dataclass(frozen=True, slots=True)
class _Plan:
    outcome: str
    duration_s: float
    end: Pose
    driven_m: float  # along the route
    odometry_m: float
    route: tuple[int, ...]


class SimRobot:
    """A seeded simulated robot on an Environment's route graph."""

    def __init__(
        self,
        env: Environment,
        *,
        seed: int = 0,
        miss_prob: float | None = None,
        profile: SimProfile | None = None,
        clock: Clock | None = None,
        start: Pose | None = None,
    ) -> None:
        self.env = env
        self.profile = profile or PROFILES["default"]
        self.miss_prob = self.profile.miss_prob if miss_prob is None else miss_prob
        if not 0.0 <= self.miss_prob <= 1.0:
            raise ValueError(f"miss probability {self.miss_prob} is not within [0, 1]")
        self.clock: Clock = clock or SimClock()
        self._rng = random.Random(seed)
        # AMCL initialises at the map origin; the first logged goal distance (0.50 m to
        # toilet_m at (0.5, 0)) shows the robots' pose there before their first goal.
        self._pose = start or Pose(0.0, 0.0, 0.0)
        self.seed = seed
        self._routes: dict[tuple[int, int], tuple[list[int], list[tuple[float, float]]]] = {}

    def pose(self) -> Pose:
        """The current (localised) pose."""
        return self._pose

    def camera_jpeg(self) -> bytes | None:
        """The sim has no camera."""
        return None

    def spinning(self) -> bool:
        """The sim never runs a Spin behaviour on its own."""
        return False

    def navigate(self, node_id: int) -> NavResult:
        """Drive to a node; returns once the (simulated or paced) run is over."""
        start = self._pose
        plan = self._plan(start, node_id)
        t0 = self.clock.now()
        try:
            self.clock.sleep(plan.duration_s)
        except BaseException:
            # Interrupted while paced (--realtime): stop where the elapsed time puts us.
            share = min(1.0, (self.clock.now() - t0) / plan.duration_s) if plan.duration_s else 0
            self._pose = self._partial(start, plan, share)
            raise
        self._pose = plan.end
        goal = self.env.nodes[node_id]
        return NavResult(
            outcome=plan.outcome,
            nav_total_s=round(plan.duration_s, 2),
            start_pose=start,
            end_pose=plan.end,
            xy_error_m=euclidean(plan.end.x, plan.end.y, goal.x, goal.y),
            distance_traveled_m=plan.odometry_m,
            reroute_count=0,
            extra={"route": list(plan.route)},
        )

    def _route(self, start: Pose, node_id: int) -> tuple[list[int], list[tuple[float, float]]]:
        entry = self.env.nearest_node(start.x, start.y)
        key = (entry, node_id)
        if key not in self._routes:  # the graph is fixed for a run: plan each pair once
            path, _ = self.env.shortest_path(entry, node_id)
            self._routes[key] = (path, [(self.env.nodes[n].x, self.env.nodes[n].y) for n in path])
        path, nodes = self._routes[key]
        return path, [(start.x, start.y), *nodes]

    def _plan(self, start: Pose, node_id: int) -> _Plan:
        p, rng = self.profile, self._rng
        goal = self.env.nodes[node_id]
        if euclidean(start.x, start.y, goal.x, goal.y) <= p.goal_tolerance_m:
            return _Plan(Outcome.MISSION_COMPLETE, 0.0, start, 0.0, 0.0, (node_id,))
        try:
            path, points = self._route(start, node_id)
        except EnvError:
            t = max(0.0, rng.gauss(p.fallback_time_s, 0.4))
            return _Plan(Outcome.FALLBACK_MISSED, t, start, 0.0, 0.0, ())
        length = _length(points)
        v_max = self.env.policy.linear_max_ms or 0.5
        if rng.random() < self.miss_prob:
            driven = length * rng.uniform(*p.miss_share)
            x, y, heading = _along(points, driven)
            end = Pose(x + rng.gauss(0, 0.05), y + rng.gauss(0, 0.05), _wrap(heading + math.pi))
            t = max(driven / v_max, rng.gauss(p.miss_time_mean_s, p.miss_time_sd_s))
            odo = driven * max(0.0, rng.gauss(p.odometry_ratio, p.odometry_sd))
            return _Plan(Outcome.MISSED, t, end, driven, odo, tuple(path))
        err = min(max(rng.gauss(p.error_mean_m, p.error_sd_m), 0.02), p.goal_tolerance_m + 0.15)
        bearing = rng.uniform(-math.pi, math.pi)
        _, _, heading = _along(points, length)
        end = Pose(
            goal.x + err * math.cos(bearing),
            goal.y + err * math.sin(bearing),
            _wrap(heading + rng.gauss(0, p.yaw_sd_rad)),
        )
        t = p.planning_s + length / (v_max * p.speed_factor) + rng.gauss(0, p.time_sd_s)
        t = max(t, length / v_max)
        odo = length * max(0.0, rng.gauss(p.odometry_ratio, p.odometry_sd))
        return _Plan(Outcome.MISSION_COMPLETE, t, end, length, odo, tuple(path))

    def _partial(self, start: Pose, plan: _Plan, share: float) -> Pose:
        if not plan.route or plan.driven_m == 0:
            return start
        _, points = self._route(start, plan.route[-1])
        x, y, heading = _along(points, plan.driven_m * share)
        return Pose(x, y, heading)
