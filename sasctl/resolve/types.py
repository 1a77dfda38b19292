"""What L3a answers for one instruction: the Resolution and its method."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from sasctl.audit.method import Method

# "paper": Algorithm 1 exactly (Steps 0-6, plus the negation and near-tie refusals sasctl always
# applies); "semantic": the same, then the semantic step when Steps 0-6 fail.
Cascade = Literal["paper", "semantic"]
CASCADES: tuple[Cascade, ...] = ("semantic", "paper")
# How the semantic cascade rewrote an instruction before an answer was found (extra.semantic_rewrite
# .rules, the schema's enum): the goal clause alone, what a negation leaves, the rest once a
# landmark is set aside, the class the instruction asks for instead of the one a step answered,
# the part nearest the robot of one room named alone, a bare room number spelled as the room, a
# word respelled as the map's, a Romanian gloss.
REWRITE_RULES = (
    "goal_clause",
    "negation_remainder",
    "landmark_set_aside",
    "asked_class",
    "one_room",
    "room_number",
    "respelling",
    "gloss",
)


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
    # The semantic cascade's rewrites before the answer was found (outermost first: "ro_gloss",
    # "goal_clause", ...) and the text that finally answered; () for an answer to the text as
    # given. Logged as extra.semantic_rewrite (schema 2.2) so M3 and stats can tell them apart.
    rewrites: tuple[str, ...] = ()
    resolved_text: str | None = None

    @property
    def rewrite(self) -> dict[str, Any] | None:
        """extra.semantic_rewrite: the rules applied and the text resolved, or None."""
        if not self.rewrites:
            return None
        return {"rules": list(self.rewrites), "text": self.resolved_text}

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
