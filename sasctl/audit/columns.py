"""The documented columns of the decision and startup frames, and how each is read from a record.

Each column is (name, dtype, path): `path` walks nested objects, so `("timing", "resolve_ms")`
becomes column `resolve_ms`. A missing field, or one of the wrong type, is null, never a crash.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import polars as pl

Path_ = tuple[str | int, ...]
Column = tuple[str, Any, Path_]

# confirmation.payload.identified_objects: what the VLM saw, where in the frame, how salient.
OBJECT_FIELDS = ("label", "position")
OBJECTS = pl.List(pl.Struct({f: pl.String for f in OBJECT_FIELDS}))

# Columns added by the reader rather than read from the decision record itself.
CONTEXT: list[Column] = [
    ("file", pl.String, ()),
    ("line", pl.Int64, ()),
    ("session_group", pl.String, ()),
    ("session_id", pl.String, ()),
    ("schema_version", pl.String, ()),
    ("navigator_version", pl.String, ()),
    ("memory_digest_hash", pl.String, ()),
    ("memory_status", pl.String, ()),
    ("m3_preferences_count", pl.Int64, ()),
]

DECISION: list[Column] = [
    ("platform_id", pl.String, ("platform_id",)),
    ("seq", pl.Int64, ("_seq",)),
    ("timestamp", pl.Float64, ("timestamp",)),
    ("instruction", pl.String, ("instruction",)),
    ("resolution_method", pl.String, ("resolution_method",)),
    ("node_id", pl.Int64, ("node_id",)),
    ("node_name", pl.String, ("node_name",)),
    ("nav_outcome", pl.String, ("nav_outcome",)),
    ("cycle_number", pl.Int64, ("cycle_number",)),
    ("reroute_count", pl.Int64, ("reroute_count",)),
    ("allowed", pl.Boolean, ("validation", "allowed")),
    ("validation_reason", pl.String, ("validation", "reason")),
    ("checks_passed", pl.List(pl.String), ("validation", "checks_passed")),
    ("checks_failed", pl.List(pl.String), ("validation", "checks_failed")),
    ("resolve_ms", pl.Float64, ("timing", "resolve_ms")),
    ("vlm_ms", pl.Float64, ("timing", "vlm_ms")),
    ("vlm_queue_ms", pl.Float64, ("timing", "vlm_queue_ms")),
    ("nav_total_s", pl.Float64, ("timing", "nav_total_s")),
    ("confirmation_method", pl.String, ("confirmation", "confirmation_method")),
    ("signature_type", pl.String, ("confirmation", "signature_type")),
    ("confirmed", pl.Boolean, ("confirmation", "confirmed")),
    ("confirmation_confidence", pl.String, ("confirmation", "confidence")),
    ("scene_context", pl.String, ("confirmation", "scene_context")),
    ("scene_description", pl.String, ("confirmation", "scene_description")),
    ("confirmation_parse_status", pl.String, ("confirmation", "parse_status")),
    ("objects_expected", pl.List(pl.String), ("confirmation", "objects_expected")),
    ("identified_objects", OBJECTS, ("confirmation", "payload", "identified_objects")),
    ("vlm_node_id", pl.Int64, ("vlm_response", "node_id")),
    ("vlm_raw_reason", pl.String, ("vlm_response", "raw_reason")),
    ("vlm_parse_status", pl.String, ("vlm_response", "parse_status")),
    ("vlm_eval_count", pl.Int64, ("vlm_response", "eval_count")),
    ("vlm_prompt_chars", pl.Int64, ("vlm_response", "prompt_chars")),
    ("vlm_model", pl.String, ("vlm_response", "model")),
    ("image_start", pl.String, ("images", "start")),
    ("image_finish", pl.String, ("images", "finish")),
    ("start_x", pl.Float64, ("extra", "start_pose", 0)),
    ("start_y", pl.Float64, ("extra", "start_pose", 1)),
    ("start_yaw", pl.Float64, ("extra", "start_pose", 2)),
    ("end_x", pl.Float64, ("extra", "end_pose", 0)),
    ("end_y", pl.Float64, ("extra", "end_pose", 1)),
    ("end_yaw", pl.Float64, ("extra", "end_pose", 2)),
    ("xy_error_m", pl.Float64, ("extra", "xy_error_m")),
    ("distance_traveled_m", pl.Float64, ("extra", "distance_traveled_m")),
    ("m3_promotion_triggered", pl.Boolean, ("extra", "m3_promotion_triggered")),
    ("m3_preference_idx", pl.Int64, ("extra", "m3_match_info", "preference_idx")),
    ("m3_jaccard", pl.Float64, ("extra", "m3_match_info", "jaccard_score")),
    ("m3_matched_example", pl.String, ("extra", "m3_match_info", "matched_example")),
    ("m3_frequency", pl.Int64, ("extra", "m3_match_info", "frequency")),
    ("m3_threshold", pl.Float64, ("extra", "m3_match_info", "threshold")),
    ("resolution_step", pl.Int64, ("extra", "resolution_step")),
    ("escalation_reason", pl.String, ("extra", "escalation_reason")),
    ("negation_markers", pl.List(pl.String), ("extra", "negation_markers")),
    ("digest_content_md5", pl.String, ("extra", "digest_content_md5")),
    # Schema 2.2: the L3a semantic step (extra.semantic_match).
    ("semantic_target", pl.String, ("extra", "semantic_match", "target")),
    ("semantic_score", pl.Float64, ("extra", "semantic_match", "score")),
    ("semantic_runner_up", pl.String, ("extra", "semantic_match", "runner_up")),
    ("semantic_margin", pl.Float64, ("extra", "semantic_match", "margin")),
    ("semantic_model_id", pl.String, ("extra", "semantic_match", "model_id")),
    ("affordances_md5", pl.String, ("extra", "semantic_match", "affordances_md5")),
]

STARTUP: list[Column] = [
    ("file", pl.String, ()),
    ("line", pl.Int64, ()),
    ("session_group", pl.String, ()),
    ("session_id", pl.String, ()),
    ("platform_id", pl.String, ("platform_id",)),
    ("timestamp", pl.Float64, ("timestamp",)),
    ("version", pl.String, ("version",)),
    ("schema_version", pl.String, ("audit_schema_version",)),
    ("vlm_model", pl.String, ("vlm_model",)),
    ("policy_path", pl.String, ("policy_path",)),
    ("context_server", pl.String, ("context_server",)),
    ("poi_signatures_loaded", pl.Int64, ("poi_signatures_loaded",)),
    ("pose_based_radius_m", pl.Float64, ("pose_based_radius_m",)),
    ("memory_digest_path", pl.String, ("memory_digest_path",)),
    ("memory_status", pl.String, ("memory_status",)),
    ("memory_loaded", pl.Boolean, ("memory_loaded",)),
    ("m3_preferences_count", pl.Int64, ("m3_preferences_count",)),
    ("m3_jaccard_threshold", pl.Float64, ("m3_jaccard_threshold",)),
    ("memory_digest_hash", pl.String, ("memory_digest_hash",)),
    ("memory_digest_size_bytes", pl.Int64, ("memory_digest_size_bytes",)),
    ("architecture", pl.String, ("platform_profile", "architecture")),
    ("platform_description", pl.String, ("platform_profile", "description")),
    ("git_commit", pl.String, ("git_commit",)),
    ("git_dirty", pl.Boolean, ("git_dirty",)),
    ("geojson_md5", pl.String, ("geojson_md5",)),
    ("route_graph_md5", pl.String, ("route_graph_md5",)),
]


def _as_float(v: Any) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def _as_int(v: Any) -> int | None:
    return v if isinstance(v, int) and not isinstance(v, bool) else None


def _as_str(v: Any) -> str | None:
    return v if isinstance(v, str) else None


def _as_bool(v: Any) -> bool | None:
    return v if isinstance(v, bool) else None


def _as_strs(v: Any) -> list[str] | None:
    return [s for s in v if isinstance(s, str)] if isinstance(v, list) else None


def _as_objects(v: Any) -> list[dict[str, str | None]] | None:
    if not isinstance(v, list):
        return None
    return [{f: _as_str(o.get(f)) for f in OBJECT_FIELDS} for o in v if isinstance(o, dict)]


def coercer(dtype: Any) -> Callable[[Any], Any]:
    """The function that turns a JSON value into this column's type, or None."""
    if dtype == OBJECTS:
        return _as_objects
    if dtype == pl.Float64:
        return _as_float
    if dtype == pl.Int64:
        return _as_int
    if dtype == pl.Boolean:
        return _as_bool
    if dtype == pl.String:
        return _as_str
    return _as_strs


def getter(path: Path_) -> Callable[[dict[str, Any]], Any]:
    """A function that walks `path` in a record; anything missing on the way gives None."""
    if len(path) == 1:
        key = str(path[0])
        return lambda rec: rec.get(key)

    def walk(rec: dict[str, Any]) -> Any:
        cur: Any = rec
        for step in path:
            if isinstance(step, int):
                if not isinstance(cur, list) or len(cur) <= step:
                    return None
            elif not isinstance(cur, dict):
                return None
            cur = cur[step] if isinstance(step, int) else cur.get(step)
        return cur

    return walk


def schema(columns: list[Column]) -> dict[str, Any]:
    """Polars schema of a column list."""
    return {name: dtype for name, dtype, _ in columns}
