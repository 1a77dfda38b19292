"""The decision record, once: its method and outcome values, its fields, and the typed draft.

`DECISION_FIELDS` is the one table of where each field sits in a logged `decision` line. The
writer (`decision_record`) builds the nested record from it, in its order; the reader's flat
columns (`audit/columns.py`) are its entries that name a `column`; and the tests check that
the fields it marks `required` are exactly the ones `schemas/audit_v2.json` requires. A field
that the reader flattens out of a larger object (`validation.allowed`) has no `attr`: the
writer writes the whole object from the draft attribute of its parent.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Protocol

# The record's method values live in their own module (the resolver loads only them).
from sasctl.audit.method import ESCALATED_METHODS as ESCALATED_METHODS
from sasctl.audit.method import FAST_PATH_METHODS as FAST_PATH_METHODS
from sasctl.audit.method import L3A_METHODS as L3A_METHODS
from sasctl.audit.method import LOGGED_METHODS as LOGGED_METHODS
from sasctl.audit.method import Method as Method
from sasctl.env import Pose


class Outcome(StrEnum):
    """`nav_outcome`: what the robot did (the first four from a backend)."""

    MISSION_COMPLETE = "mission_complete"
    MISSED = "missed"
    FALLBACK_MISSED = "fallback_missed"
    ABORTED = "aborted"  # second Ctrl-C during navigation
    NOT_EXECUTED = "not_executed"  # escalated and no L3b answer
    VLM_FAILED = "vlm_failed"  # an L3b call was made but gave no usable node (2.1 logs' value)
    BLOCKED = "blocked"  # the validator refused the proposed action
    CLARIFICATION = "clarification_requested"  # negated instruction


class Kind(StrEnum):
    """A field's JSON shape; the reader maps each to a column dtype, the writer converts."""

    STR = "str"
    INT = "int"
    FLOAT = "float"
    BOOL = "bool"
    STRS = "strs"  # list of strings
    OBJECTS = "objects"  # list of {label, position}
    DETECTIONS = "detections"  # list of admitted live objects (perception.admitted)
    OBJECT = "object"  # written whole from the draft
    LIST = "list"  # written whole from the draft (a tuple becomes a list)
    POSE = "pose"  # [x, y, yaw]


@dataclass(frozen=True, slots=True)
class Field:
    """Where one value sits in a decision record, and how the writer and reader treat it."""

    path: tuple[str, ...]
    kind: Kind
    column: str | None = None  # its flat column in the decision frame
    attr: str | None = None  # the `Decision` attribute the writer takes it from
    required: bool = False  # the schema requires it wherever its parent object is present
    index: int | None = None  # one element of a list-valued field (pose components)
    digits: int | None = None  # rounded to this many decimals when written
    omit_none: bool = False  # left out of the record when None

    @property
    def read_path(self) -> tuple[str | int, ...]:
        """The path the reader walks (with the list index, if any)."""
        return self.path if self.index is None else (*self.path, self.index)


def _f(path: str, kind: Kind, column: str | None = None, **kw: Any) -> Field:
    return Field(tuple(path.split(".")), kind, column, **kw)


S, N, F, B, L = Kind.STR, Kind.INT, Kind.FLOAT, Kind.BOOL, Kind.STRS

# In the order the writer emits them (the order of the v4.8 logs).
DECISION_FIELDS: tuple[Field, ...] = (
    _f("_type", S, attr="record_type", required=True),
    _f("_seq", N, "seq", attr="seq"),
    _f("timestamp", F, "timestamp", attr="timestamp", required=True),
    _f("platform_id", S, "platform_id", attr="platform_id", required=True),
    _f("instruction", S, "instruction", attr="instruction", required=True),
    _f("resolution_method", S, "resolution_method", attr="resolution_method", required=True),
    _f("node_id", N, "node_id", attr="node_id", required=True),
    _f("node_name", S, "node_name", attr="node_name"),
    _f("validation", Kind.OBJECT, attr="validation"),
    _f("validation.allowed", B, "allowed", required=True),
    _f("validation.reason", S, "validation_reason"),
    _f("validation.checks_passed", L, "checks_passed"),
    _f("validation.checks_failed", L, "checks_failed"),
    _f("nav_outcome", S, "nav_outcome", attr="nav_outcome", required=True),
    _f("cycle_number", N, "cycle_number", attr="cycle_number"),
    _f("timing", Kind.OBJECT, attr="timing", required=True),
    _f("timing.resolve_ms", F, "resolve_ms", required=True),
    _f("timing.vlm_ms", F, "vlm_ms"),
    _f("timing.vlm_queue_ms", F, "vlm_queue_ms"),
    _f("timing.nav_total_s", F, "nav_total_s"),
    _f("reroute_count", N, "reroute_count", attr="reroute_count"),
    _f("blocked_attempts", Kind.LIST, attr="blocked_attempts"),
    _f("confirmation", Kind.OBJECT, attr="confirmation"),
    _f("confirmation.confirmation_method", S, "confirmation_method", required=True),
    _f("confirmation.signature_type", S, "signature_type"),
    _f("confirmation.confirmed", B, "confirmed", required=True),
    _f("confirmation.confidence", S, "confirmation_confidence"),
    _f("confirmation.scene_context", S, "scene_context"),
    _f("confirmation.scene_description", S, "scene_description"),
    _f("confirmation.parse_status", S, "confirmation_parse_status"),
    _f("confirmation.objects_expected", L, "objects_expected"),
    _f("confirmation.payload.identified_objects", Kind.OBJECTS, "identified_objects"),
    _f("vlm_response", Kind.OBJECT, attr="vlm_response"),
    _f("vlm_response.node_id", N, "vlm_node_id"),
    _f("vlm_response.raw_reason", S, "vlm_raw_reason"),
    _f("vlm_response.parse_status", S, "vlm_parse_status"),
    _f("vlm_response.eval_count", N, "vlm_eval_count"),
    _f("vlm_response.prompt_chars", N, "vlm_prompt_chars"),
    _f("vlm_response.model", S, "vlm_model"),
    _f("images", Kind.OBJECT, attr="images"),
    _f("images.start", S, "image_start"),
    _f("images.finish", S, "image_finish"),
    _f("extra.start_pose", Kind.POSE, attr="start_pose", digits=4),
    *(_f("extra.start_pose", F, f"start_{c}", index=i) for i, c in enumerate(("x", "y", "yaw"))),
    _f("extra.end_pose", Kind.POSE, attr="end_pose", digits=4),
    *(_f("extra.end_pose", F, f"end_{c}", index=i) for i, c in enumerate(("x", "y", "yaw"))),
    _f("extra.distance_traveled_m", F, "distance_traveled_m", attr="distance_traveled_m", digits=3),
    _f("extra.m3_promotion_triggered", B, "m3_promotion_triggered", attr="m3_promotion_triggered"),
    _f("extra.m3_match_info", Kind.OBJECT, attr="m3_match_info"),
    _f("extra.m3_match_info.preference_idx", N, "m3_preference_idx"),
    _f("extra.m3_match_info.jaccard_score", F, "m3_jaccard", required=True),
    _f("extra.m3_match_info.matched_example", S, "m3_matched_example"),
    _f("extra.m3_match_info.frequency", N, "m3_frequency"),
    _f("extra.m3_match_info.threshold", F, "m3_threshold"),
    _f("extra.resolution_step", N, "resolution_step", attr="resolution_step"),
    _f("extra.escalation_reason", S, "escalation_reason", attr="escalation_reason"),
    _f("extra.negation_markers", L, "negation_markers", attr="negation_markers"),
    _f("extra.negation_forbidden_nodes", Kind.LIST, attr="negation_forbidden_nodes"),
    # Backend-specific values (battery, live detections) merge into `extra` here.
    _f("extra", Kind.OBJECT, attr="nav_extra"),
    _f("extra.xy_error_m", F, "xy_error_m", attr="xy_error_m", digits=3, omit_none=True),
    _f("extra.digest_content_md5", S, "digest_content_md5"),
    # Schema 2.2: what the semantic step scored (answers and the escalations it considered).
    _f("extra.semantic_match", Kind.OBJECT, attr="semantic_match", omit_none=True),
    _f("extra.semantic_match.target", S, "semantic_target", required=True),
    _f("extra.semantic_match.score", F, "semantic_score", required=True),
    _f("extra.semantic_match.runner_up", S, "semantic_runner_up", required=True),
    _f("extra.semantic_match.margin", F, "semantic_margin", required=True),
    _f("extra.semantic_match.threshold", F, "semantic_threshold", required=True),
    _f("extra.semantic_match.margin_required", F, "semantic_margin_required", required=True),
    _f("extra.semantic_match.model_id", S, "semantic_model_id", required=True),
    _f("extra.semantic_match.affordances_md5", S, "affordances_md5", required=True),
    # Schema 2.2: an answer found only after the semantic cascade rewrote the instruction (the
    # rules, outermost first, and the text that answered), even when Steps 0-6 answered that text.
    _f("extra.semantic_rewrite", Kind.OBJECT, attr="semantic_rewrite", omit_none=True),
    _f("extra.semantic_rewrite.rules", L, "semantic_rewrite_rules", required=True),
    _f("extra.semantic_rewrite.text", S, "semantic_rewrite_text", required=True),
    # The v4.8 perception filter's verdicts: only where a robot reports live detections.
    _f("perception", Kind.OBJECT, attr="perception", omit_none=True),
    _f("perception.admitted", Kind.DETECTIONS, "perception_admitted", required=True),
)


class Verdict(Protocol):
    """The executive contract's validation result, as the record needs it."""

    @property
    def allowed(self) -> bool: ...

    @property
    def reason(self) -> str | None: ...

    def record(self) -> dict[str, Any]: ...


@dataclass(slots=True)
class Decision:
    """One instruction, start to finish: the navigator fills it, the writer logs it."""

    seq: int
    platform_id: str
    instruction: str
    cycle_number: int
    start_pose: Pose
    end_pose: Pose
    timing: dict[str, float]
    resolution_method: Method = Method.ESCALATED
    node_id: int | None = None
    node_name: str | None = None
    nav_outcome: Outcome | str = Outcome.NOT_EXECUTED  # a backend may report its own outcome
    timestamp: float = 0.0
    validation: Verdict | None = None
    resolution_step: int | None = None
    escalation_reason: str | None = None
    m3_match_info: dict[str, Any] | None = None
    semantic_match: dict[str, Any] | None = None  # extra.semantic_match (schema 2.2)
    semantic_rewrite: dict[str, Any] | None = None  # extra.semantic_rewrite (schema 2.2)
    negation_markers: tuple[str, ...] = ()
    negation_forbidden_nodes: tuple[int, ...] = ()
    xy_error_m: float | None = None
    distance_traveled_m: float = 0.0
    reroute_count: int = 0
    confirmation: dict[str, Any] | None = None
    vlm_response: dict[str, Any] | None = None
    images: dict[str, str | None] = field(default_factory=dict)
    blocked_attempts: tuple[dict[str, Any], ...] = ()
    nav_extra: dict[str, Any] = field(default_factory=dict)  # backend-specific (yolo, battery)
    perception: dict[str, Any] | None = None  # the v4.8 filter's verdicts (live robots only)
    record_type: str = "decision"

    @property
    def moved(self) -> bool:
        """True when a navigation goal was dispatched."""
        return self.validation is not None and self.validation.allowed

    @property
    def m3_promotion_triggered(self) -> bool:
        """Step 0 answered (the logs' `extra.m3_promotion_triggered`)."""
        return self.resolution_method == Method.M3_PREFERENCE


def _written(f: Field, value: Any) -> Any:
    if f.kind == Kind.POSE:
        return [round(v, f.digits or 4) for v in value.as_list()]
    if isinstance(value, StrEnum):
        return value.value
    if f.digits is not None and isinstance(value, float):
        return round(value, f.digits)
    if f.kind == Kind.LIST:
        return list(value)
    if f.kind == Kind.STRS:
        return list(value)
    if f.kind == Kind.OBJECT and hasattr(value, "record"):
        return value.record()
    return value


WRITTEN: tuple[tuple[Field, str], ...] = tuple(
    (f, f.attr) for f in DECISION_FIELDS if f.attr is not None
)


def decision_record(d: Decision) -> dict[str, Any]:
    """The `decision` line of a Decision, every field in `DECISION_FIELDS` order."""
    rec: dict[str, Any] = {}
    for f, attr in WRITTEN:
        value = getattr(d, attr)
        if value is None and f.omit_none:
            continue
        parent = rec
        for key in f.path[:-1]:
            parent = parent.setdefault(key, {})
        leaf = f.path[-1]
        if value is not None and f.kind == Kind.OBJECT and isinstance(parent.get(leaf), dict):
            parent[leaf].update(value)  # backend extras merge into `extra`
        else:
            parent[leaf] = None if value is None else _written(f, value)
    return rec


def required_paths() -> Iterator[tuple[str, ...]]:
    """The paths the table marks required (for the schema test)."""
    return (f.path for f in DECISION_FIELDS if f.required)


def columns() -> Iterator[tuple[str, Kind, tuple[str | int, ...]]]:
    """(column, kind, path) of every field the reader flattens, in table order."""
    for f in DECISION_FIELDS:
        if f.column is not None and f.kind not in (Kind.OBJECT, Kind.LIST, Kind.POSE):
            yield f.column, f.kind, f.read_path
