"""The values that cross the navigator's seams: robot backends and post-arrival confirmation.

The navigator drives a RobotBackend (DESIGN.md "Seams"); visual confirmation returns a
Confirmation so the navigator can log it without knowing how it was produced.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from sasctl.env import Pose


@dataclass(frozen=True, slots=True)
class NavResult:
    """What a robot backend reports after a navigation goal."""

    outcome: str  # mission_complete | missed | fallback_missed | aborted
    nav_total_s: float
    start_pose: Pose
    end_pose: Pose
    xy_error_m: float
    distance_traveled_m: float
    reroute_count: int = 0
    extra: dict[str, Any] = field(default_factory=dict)


class RobotBackend(Protocol):
    """A robot: sim, HTTP bridge (§4.6) or Nav2."""

    def pose(self) -> Pose: ...

    def camera_jpeg(self) -> bytes | None: ...

    def navigate(self, node_id: int) -> NavResult: ...

    def spinning(self) -> bool: ...


@dataclass(frozen=True, slots=True)
class Confirmation:
    """Post-arrival confirmation (§4.4); logged in `confirmation`, never changes the outcome."""

    record: dict[str, Any]  # exactly the logs' `confirmation` object
