"""The values that cross module boundaries in `navigate`: resolutions, poses, seams.

The resolver returns a Resolution; the navigator drives a RobotBackend and, on the L3b path,
a VlmBackend (DESIGN.md "Seams"). L3b reasoning and visual confirmation return L3bDecision and
Confirmation so the navigator can log them without knowing how they were produced.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

Method = Literal["L3a_m3_preference", "L3a_deterministic", "escalate"]


@dataclass(frozen=True, slots=True)
class Pose:
    """Robot pose in the map frame (metres, radians)."""

    x: float
    y: float
    yaw: float = 0.0

    def as_list(self) -> list[float]:
        """[x, y, yaw] as the logs' start_pose / end_pose."""
        return [self.x, self.y, self.yaw]


@dataclass(frozen=True, slots=True)
class Resolution:
    """What L3a answered for one instruction (or why it escalated)."""

    instruction: str
    node_id: int | None
    node_name: str | None
    method: Method
    step: int | None
    reason: str
    resolve_ms: float
    match: dict[str, Any] | None = None  # the logs' extra.m3_match_info shape
    candidates: dict[str, Any] = field(default_factory=dict)  # per step, what it saw
    negation_markers: tuple[str, ...] = ()
    forbidden_nodes: tuple[int, ...] = ()

    @property
    def escalated(self) -> bool:
        """True when L3a could not answer and L3b (or a refusal) must take over."""
        return self.method == "escalate"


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
class VlmReply:
    """A model's reply text plus what the server said about producing it."""

    text: str
    model: str
    timing: dict[str, Any] = field(default_factory=dict)  # Ollama: total_duration, eval_count, ...
    queue_ms: float = 0.0


class VlmBackend(Protocol):
    """A vision-language model endpoint: Ollama over HTTP, or a replay of recorded replies."""

    def chat(
        self, messages: list[dict[str, Any]], images: list[bytes], options: dict[str, Any]
    ) -> VlmReply: ...


@dataclass(frozen=True, slots=True)
class L3bDecision:
    """The outcome of an L3b call: a node (to be validated) or a failure with the raw reply."""

    node_id: int | None
    reason: str
    parse_status: str  # ok | no_json | bad_node_id | transport_error | ...
    raw_reply: str | None
    vlm_ms: float
    queue_ms: float = 0.0
    model: str | None = None
    details: dict[str, Any] = field(
        default_factory=dict
    )  # prompt_chars, image_chars, ollama timing


@dataclass(frozen=True, slots=True)
class Confirmation:
    """Post-arrival confirmation (§4.4); logged in `confirmation`, never changes the outcome."""

    record: dict[str, Any]  # exactly the logs' `confirmation` object
