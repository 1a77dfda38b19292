"""Shared pieces of the `sasctl run` tests: a scripted robot, a navigator factory, log readers."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import orjson

from sasctl.audit.writer import AuditWriter
from sasctl.digest.load import LoadedDigest, load_digest
from sasctl.env import Environment, Pose, default_env, euclidean
from sasctl.navigate.backends.sim import SimRobot
from sasctl.navigate.clock import SimClock
from sasctl.navigate.confirm import ConfirmFn
from sasctl.navigate.navigator import EscalateFn, Navigator
from sasctl.navigate.provenance import provenance
from sasctl.navigate.records import RunInfo
from sasctl.navigate.types import NavResult, RobotBackend
from sasctl.resolve.resolver import Resolver
from tests.conftest import MEMORY

DIGEST_B = MEMORY / "memory_digest_97241265.json"  # sessions B and C: 6 promotions


class ScriptedRobot:
    """A robot that arrives exactly (or fails as told) and records every call."""

    def __init__(
        self,
        env: Environment,
        start: Pose = Pose(0.0, 0.0, 0.0),
        jpeg: bytes | None = None,
        outcome: str = "mission_complete",
        on_navigate: Callable[[int], None] | None = None,
    ) -> None:
        self.env = env
        self._pose = start
        self.jpeg = jpeg
        self.outcome = outcome
        self.on_navigate = on_navigate
        self.goals: list[int] = []
        self.camera_calls = 0
        self.spin = False

    def pose(self) -> Pose:
        return self._pose

    def camera_jpeg(self) -> bytes | None:
        self.camera_calls += 1
        return self.jpeg

    def spinning(self) -> bool:
        return self.spin

    def navigate(self, node_id: int) -> NavResult:
        self.goals.append(node_id)
        if self.on_navigate:
            self.on_navigate(node_id)
        start = self._pose
        n = self.env.nodes[node_id]
        end = Pose(n.x, n.y, 0.0) if self.outcome == "mission_complete" else start
        self._pose = end
        return NavResult(
            self.outcome,
            12.0,
            start,
            end,
            euclidean(end.x, end.y, n.x, n.y),
            euclidean(start.x, start.y, end.x, end.y),
        )


def make_navigator(
    logs: Path,
    *,
    robot: RobotBackend | None = None,
    env: Environment | None = None,
    digest: LoadedDigest | None = None,
    escalate: EscalateFn | None = None,
    confirm: ConfirmFn | None = None,
    platform: str = "xplorer-c",
    seed: int = 7,
) -> Navigator:
    """A navigator over the FIIR corridor (or `env`) writing into `logs`."""
    env = env or default_env()
    digest = digest if digest is not None else load_digest(DIGEST_B)
    clock = SimClock(start=1_800_000_000.0)
    robot = robot or SimRobot(env, seed=seed, clock=clock)
    writer = AuditWriter.create(logs, platform, clock.now())
    run = RunInfo(platform, "test", provenance())
    return Navigator(
        env,
        Resolver.from_digest(env, digest),
        robot,
        writer,
        run,
        digest,
        clock,
        escalate=escalate,
        confirm=confirm,
    )


def records(path: Path) -> list[dict[str, Any]]:
    """Every complete JSON line of a log."""
    return [orjson.loads(line) for line in path.read_bytes().splitlines() if line.strip()]


def decisions(path: Path) -> list[dict[str, Any]]:
    """The decision records of a log."""
    return [r for r in records(path) if r["_type"] == "decision"]
