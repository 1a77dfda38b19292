"""What L3a answers for one instruction: the Resolution and its method."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

Method = Literal["L3a_m3_preference", "L3a_deterministic", "L3a_semantic", "escalate"]
# "paper": Algorithm 1 exactly (Steps 0-6, plus the negation and near-tie refusals sasctl always
# applies); "semantic": the same, then the semantic step when Steps 0-6 fail.
Cascade = Literal["paper", "semantic"]
CASCADES: tuple[Cascade, ...] = ("semantic", "paper")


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
    semantic: dict[str, Any] | None = None  # the semantic step's extra.semantic_match

    @property
    def escalated(self) -> bool:
        """True when L3a could not answer and L3b (or a refusal) must take over."""
        return self.method == "escalate"
