"""The documented columns of the decision and startup frames, and how each is read from a record.

The decision columns derive from `audit/record.py`'s field table (the writer uses the same one).

Each column is (name, dtype, path): `path` walks nested objects, so `("timing", "resolve_ms")`
becomes column `resolve_ms`. A missing field, or one of the wrong type, is null, never a crash.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import polars as pl

from sasctl.audit.record import Kind
from sasctl.audit.record import columns as record_columns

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

# The decision columns are the fields of the one record table that name a column.
DTYPES: dict[Kind, Any] = {
    Kind.STR: pl.String,
    Kind.INT: pl.Int64,
    Kind.FLOAT: pl.Float64,
    Kind.BOOL: pl.Boolean,
    Kind.STRS: pl.List(pl.String),
    Kind.OBJECTS: OBJECTS,
}
DECISION: list[Column] = [(name, DTYPES[kind], path) for name, kind, path in record_columns()]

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
