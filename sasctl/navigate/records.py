"""The audit records the navigator writes, built as the v4.8 logs shape them (schema 2.1).

`session_start`, `navigator_startup` (with the 2.1 provenance fields sasctl can know),
one `decision` per instruction and `shutdown`. Every field `schemas/audit_v2.json` defines for
a decision is present; optional values that do not apply are null or omitted, never invented.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sasctl.contract import Validation
from sasctl.digest.load import LoadedDigest
from sasctl.env import Environment, Pose
from sasctl.navigate.provenance import Provenance

AUDIT_SCHEMA_VERSION = "2.1"

# Outcomes of decisions on which the robot did not move (the schema fixes only the negation one).
NOT_EXECUTED = "not_executed"  # escalated and no L3b answer
VLM_FAILED = "vlm_failed"  # an L3b call was made but gave no usable node (2.1 logs' value)
BLOCKED = "blocked"  # the validator refused the proposed action
CLARIFICATION = "clarification_requested"  # negated instruction


@dataclass(frozen=True, slots=True)
class RunInfo:
    """What the startup record says about this run, beyond env and digest."""

    platform_id: str
    backend: str
    provenance: Provenance
    vlm_model: str | None = None
    context_server: str | None = None
    platform_profile: dict[str, Any] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)  # backend settings (seed, miss prob)
    # 2.1 VLM provenance from the endpoint check: ollama_version, vlm_model_digest, ...
    vlm_provenance: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Decision:
    """One instruction, start to finish: what the navigator logs and the status line shows."""

    timestamp: float
    seq: int
    platform_id: str
    instruction: str
    method: str  # the logged resolution_method
    node_id: int | None
    node_name: str | None
    nav_outcome: str
    cycle_number: int
    start_pose: Pose
    end_pose: Pose
    timing: dict[str, float]
    validation: Validation | None = None
    resolution_step: int | None = None
    escalation_reason: str | None = None
    m3_match: dict[str, Any] | None = None
    negation_markers: tuple[str, ...] = ()
    forbidden_nodes: tuple[int, ...] = ()
    xy_error_m: float | None = None
    distance_traveled_m: float = 0.0
    reroute_count: int = 0
    confirmation: dict[str, Any] | None = None
    vlm_response: dict[str, Any] | None = None
    images: dict[str, str | None] = field(default_factory=dict)
    blocked_attempts: tuple[dict[str, Any], ...] = ()
    nav_extra: dict[str, Any] = field(default_factory=dict)  # backend-specific (yolo, battery)

    @property
    def moved(self) -> bool:
        """True when a navigation goal was dispatched."""
        return self.validation is not None and self.validation.allowed


def _pose(p: Pose) -> list[float]:
    return [round(v, 4) for v in p.as_list()]


def session_start_record(
    session_id: str, platform_id: str, timestamp: float, log_path: str, session_dir: str
) -> dict[str, Any]:
    """The first line of every log."""
    return {
        "_type": "session_start",
        "timestamp": timestamp,
        "session_id": session_id,
        "log_path": log_path,
        "session_dir": session_dir,
        "platform_id": platform_id,
    }


def startup_record(
    run: RunInfo, env: Environment, digest: LoadedDigest, timestamp: float
) -> dict[str, Any]:
    """`navigator_startup`: configuration, digest state and 2.1 provenance (`_seq` 0)."""
    md5 = env.md5()
    return {
        "_type": "navigator_startup",
        "timestamp": timestamp,
        "_seq": 0,
        "platform_id": run.platform_id,
        "version": run.provenance.version,
        "audit_schema_version": AUDIT_SCHEMA_VERSION,
        "backend": run.backend,
        "backend_settings": run.settings,
        "context_server": run.context_server,
        "vlm_model": run.vlm_model,
        "policy_path": None if env.files.policy is None else str(env.files.policy),
        "poi_signatures_loaded": sum(1 for p in env.pois if p.visual_signature_type != "none"),
        "pose_based_radius_m": env.policy.pose_confirmation_radius_m,
        "memory_digest_path": None if digest.path is None else str(digest.path),
        "memory_status": digest.status,
        "memory_loaded": digest.loaded,
        "memory_warning": digest.warning,
        "m3_preferences_count": len(digest.promotions),
        "m3_jaccard_threshold": env.policy.m3_jaccard_threshold,
        "memory_digest_hash": digest.md5,
        "memory_digest_size_bytes": digest.size_bytes,
        "platform_profile": run.platform_profile,
        "git_commit": run.provenance.git_commit,
        "git_dirty": run.provenance.git_dirty,
        "geojson_md5": md5["geojson_md5"],
        "route_graph_md5": md5["route_graph_md5"],
        "route_graph_source": str(env.files.graph),
        **{k: v for k, v in run.vlm_provenance.items() if k != "vlm_model"},
    }


def decision_record(d: Decision) -> dict[str, Any]:
    """A `decision` line with every schema field."""
    extra: dict[str, Any] = {
        "start_pose": _pose(d.start_pose),
        "end_pose": _pose(d.end_pose),
        "distance_traveled_m": round(d.distance_traveled_m, 3),
        "m3_promotion_triggered": d.method == "L3a_m3_preference",
        "m3_match_info": d.m3_match,
        "resolution_step": d.resolution_step,
        "escalation_reason": d.escalation_reason,
        "negation_markers": list(d.negation_markers),
        "negation_forbidden_nodes": list(d.forbidden_nodes),
        **d.nav_extra,
    }
    if d.xy_error_m is not None:
        extra["xy_error_m"] = round(d.xy_error_m, 3)
    return {
        "_type": "decision",
        "_seq": d.seq,
        "timestamp": d.timestamp,
        "platform_id": d.platform_id,
        "instruction": d.instruction,
        "resolution_method": d.method,
        "node_id": d.node_id,
        "node_name": d.node_name,
        "validation": None if d.validation is None else d.validation.record(),
        "nav_outcome": d.nav_outcome,
        "cycle_number": d.cycle_number,
        "timing": d.timing,
        "reroute_count": d.reroute_count,
        "blocked_attempts": list(d.blocked_attempts),
        "confirmation": d.confirmation,
        "vlm_response": d.vlm_response,
        "images": d.images,
        "extra": extra,
    }


def shutdown_record(
    platform_id: str,
    session_id: str,
    timestamp: float,
    seq: int,
    reason: str,
    decisions: int,
    uptime_s: float,
) -> dict[str, Any]:
    """The last line of a log that ended on purpose (Ctrl-C, end of input, SIGTERM)."""
    return {
        "_type": "shutdown",
        "timestamp": timestamp,
        "_seq": seq,
        "platform_id": platform_id,
        "session_id": session_id,
        "reason": reason,
        "decisions": decisions,
        "uptime_s": round(uptime_s, 3),
    }
