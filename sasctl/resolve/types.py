"""What L3a answers for one instruction: the Resolution and its method."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from sasctl.audit.method import Method

# "paper": Algorithm 1 exactly (Steps 0-6, plus the negation and near-tie refusals sasctl always
# applies); "semantic": the same, then the semantic step when Steps 0-6 fail.
Cascade = Literal["paper", "semantic"]
CASCADES: tuple[Cascade, ...] = ("semantic", "paper")


@dataclass(slots=True)
class Resolution:
    """What L3a answered for one instruction (or why it escalated); treat it as immutable.

    Not frozen: a frozen dataclass sets each of its 13 fields through object.__setattr__, 3.6
    µs of an 18 µs Step 0 answer; a plain slotted one takes 0.8 µs. (It was never hashable:
    its dict fields made hash() fail.)
    """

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
    node_refs: tuple[int, ...] = ()  # Step 1: every "node N" the instruction names, in order

    @property
    def explicit_node(self) -> int | None:
        """The one node id the instruction names explicitly ("node 5", "nodul 14"), if one."""
        return self.node_refs[0] if len(set(self.node_refs)) == 1 else None

    @property
    def escalated(self) -> bool:
        """True when L3a could not answer and L3b (or a refusal) must take over."""
        return self.method == Method.ESCALATE

    @property
    def wanted_pose(self) -> bool:
        """True when Step 6 was reached without a pose (the only step of Algorithm 1 that
        reads one): with a pose the answer could differ, without one it cannot."""
        return self.escalated and self.reason.startswith("step6_needs_pose")
