"""The audit records around the decisions, built as the v4.8 logs shape them (schema 2.1).

`session_start`, `navigator_startup` (with the 2.1 provenance fields sasctl can know) and
`shutdown`. The `decision` record itself is `sasctl.audit.record` (one field table for the
writer and the reader); optional values that do not apply are null or omitted, never invented.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sasctl.digest.load import LoadedDigest
from sasctl.env import Environment
from sasctl.navigate.provenance import Provenance

AUDIT_SCHEMA_VERSION = "2.1"
# With the semantic step on, decisions may carry L3a_semantic and extra.semantic_match (2.2);
# with `--cascade paper` the logs are 2.1, byte for byte what they were before it existed.
SEMANTIC_SCHEMA_VERSION = "2.2"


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
    # The semantic step's configuration when it is on (model id, affordance MD5, bar), else None.
    semantic: dict[str, Any] | None = None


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
        "audit_schema_version": (
            AUDIT_SCHEMA_VERSION if run.semantic is None else SEMANTIC_SCHEMA_VERSION
        ),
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
        **({} if run.semantic is None else {"semantic_step": run.semantic}),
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
