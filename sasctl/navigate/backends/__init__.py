"""Robot backends behind `RobotBackend`: `sim` (default), `bridge` (HTTP, §4.6), `nav2` (rclpy).

Each backend module is imported only when chosen, so `nav2` costs nothing where ROS is absent.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Any

from sasctl.env import Environment, Pose
from sasctl.errors import UsageError
from sasctl.navigate.clock import Clock, SimClock, WallClock
from sasctl.navigate.types import RobotBackend

KINDS = ("sim", "bridge", "nav2")


@dataclass(frozen=True, slots=True)
class BackendOptions:
    """The `run` options that choose and configure a robot."""

    kind: str = "sim"
    platform_id: str = "sim"
    seed: int = 0
    miss_prob: float | None = None
    realtime: bool = False
    start: Pose | None = None
    bridge_url: str | None = None
    bridge_paths: dict[str, str] = field(default_factory=dict)
    timeout_s: float = 5.0


@dataclass(frozen=True, slots=True)
class OpenRobot:
    """A connected robot, the clock its decisions are timed by, and what the startup logs."""

    robot: RobotBackend
    clock: Clock
    settings: dict[str, Any]
    context_server: str | None
    profile: dict[str, Any]


def open_robot(opts: BackendOptions, env: Environment) -> OpenRobot:
    """Create (and for real robots, connect to) the backend `opts.kind` names."""
    if opts.kind == "sim":
        from sasctl.navigate.backends.sim import SimRobot, profile_for

        if opts.miss_prob is not None and not 0.0 <= opts.miss_prob <= 1.0:
            raise UsageError(f"--miss-prob {opts.miss_prob:g}: a probability within [0, 1]")

        clock: Clock = WallClock() if opts.realtime else SimClock()
        prof = profile_for(opts.platform_id)
        sim = SimRobot(
            env, seed=opts.seed, miss_prob=opts.miss_prob, profile=prof, clock=clock,
            start=opts.start,
        )  # fmt: skip
        settings = {
            "seed": opts.seed,
            "miss_prob": sim.miss_prob,
            "profile": prof.name,
            "realtime": opts.realtime,
            "start_pose": sim.pose().as_list(),
        }
        profile = {"architecture": "simulated", "description": f"sasctl sim ({prof.name})"}
        return OpenRobot(sim, clock, settings, None, profile)
    if opts.kind == "bridge":
        from sasctl.navigate.backends.bridge import BridgeRobot

        if not opts.bridge_url:
            raise UsageError("--backend bridge needs --bridge-url http://ROBOT:8080")
        bridge = BridgeRobot.connect(env, opts.bridge_url, opts.bridge_paths, opts.timeout_s)
        settings = {"paths": bridge.paths, "timeout_s": opts.timeout_s}
        return OpenRobot(bridge, WallClock(), settings, opts.bridge_url, {})
    if opts.kind == "nav2":
        from sasctl.navigate.backends.nav2 import Nav2Robot

        nav2 = Nav2Robot.connect(env, opts.bridge_url, opts.bridge_paths, opts.timeout_s)
        return OpenRobot(nav2, WallClock(), {"timeout_s": opts.timeout_s}, opts.bridge_url, {})
    raise UsageError(f"--backend {opts.kind}: unknown backend; choose one of {', '.join(KINDS)}")


def close_robot(robot: RobotBackend) -> None:
    """Release a backend's connections, if it holds any."""
    close = getattr(robot, "close", None)
    if callable(close):
        with contextlib.suppress(Exception):
            close()
