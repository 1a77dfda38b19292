"""Names of the memory files and their parquet schemas: the contract between extract and digest."""

from __future__ import annotations

import re
from enum import StrEnum
from pathlib import Path
from typing import Any

import polars as pl

from sasctl.errors import UsageError, opt

M1 = "M1_environment"
M2 = "M2_temporal_patterns"
M3 = "M3_operator_preferences"
M4_ALL = "M4_platform_capabilities"
M5 = "M5_task_history"
M4_PREFIX = "M4_"
LEDGER = "refresh_ledger.jsonl"
DIGEST = "memory_digest.json"

# A platform id becomes part of a file name (M4_<platform>); the audit schema's own pattern.
PLATFORM_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


class MemoryFormat(StrEnum):
    """`--format` of `sasctl extract`."""

    jsonl = "jsonl"
    parquet = "parquet"

    @classmethod
    def parse(cls, text: str) -> MemoryFormat:
        """The format named on the command line, or a UsageError listing the choices."""
        try:
            return cls(text.lower())
        except ValueError:
            raise UsageError(f"{opt('memory_format')} {text!r}: choose jsonl or parquet") from None


def m4_name(platform: str) -> str:
    """The per-platform M4 file stem, e.g. `M4_xplorer-b`."""
    return f"{M4_PREFIX}{platform}"


def memory_path(directory: Path, stem: str, fmt: MemoryFormat) -> Path:
    """`directory/stem.jsonl` or `directory/stem.parquet`."""
    return directory / f"{stem}.{fmt.value}"


def is_memory_file(path: Path) -> bool:
    """True for a file this package writes (M1..M5 in either format)."""
    if path.suffix not in (".jsonl", ".parquet"):
        return False
    stem = path.stem
    return stem in (M1, M2, M3, M4_ALL, M5) or (
        stem.startswith(M4_PREFIX) and PLATFORM_ID.match(stem[len(M4_PREFIX) :]) is not None
    )


# Parquet column types, for the data team's engines (DuckDB, Spark, Trino): times are
# timestamp[us, UTC]; count and rate tables keyed by platform, method or class are maps; POI
# attributes (keys differ per POI) are a struct of every key seen; M5 keeps `file`, `line` and
# `session_id` so a row joins back to its audit record. JSONL stays the published format.
_F, _I, _S, _B = pl.Float64, pl.Int64, pl.String, pl.Boolean
TIME = pl.Datetime("us", "UTC")
MAP_INT = "map<string,int64>"
MAP_FLOAT = "map<string,double>"
STRUCT = "struct"  # inferred from the records
PARQUET_SCHEMAS: dict[str, dict[str, Any]] = {
    M1: {
        "obj_id": _S,
        "class_name": _S,
        "category": _S,
        "visual_signature_type": _S,
        "nearest_node_id": _I,
        "coordinates": pl.List(_F),
        "attributes": STRUCT,
        "visit_count": _I,
        "success_rate": _F,
        "mean_nav_time_s": _F,
        "mean_confidence": _S,
        "position_distribution": MAP_INT,
        "last_observed": TIME,
        "unreliable": _B,
        "visit_count_by_platform": MAP_INT,
        "success_rate_by_platform": MAP_FLOAT,
    },
    M2: {
        "pattern_id": _S,
        "node_id": _I,
        "description": _S,
        "keywords": pl.List(_S),
        "sample_text": _S,
        "confidence": _F,
        "observations": _I,
        "total_visits": _I,
        "evidence_seqs": pl.List(_I),
        "last_updated": TIME,
    },
    M3: {
        "instruction_key": pl.List(_S),
        "instruction_examples": pl.List(_S),
        "resolved_node_id": _I,
        "frequency": _I,
        "consistency": _F,
        "method_distribution": MAP_INT,
        "last_resolution_method": _S,
        "last_seen": TIME,
        "ready_for_l3a_promotion": _B,
    },
    M4_ALL: {
        "platform": _S,
        "navigator_version": _S,
        "audit_schema_version": _S,
        "vlm_model": _S,
        "pose_based_radius_m": _F,
        "context_server": _S,
        "static_objects_count": _I,
        "pois_classified_count": _I,
        "signature_distribution": MAP_INT,
        "category_distribution": MAP_INT,
        "memory_loaded": _B,
        "m3_preferences_count": _I,
        "last_startup": TIME,
    },
    M5: {
        "timestamp": TIME,
        "platform_id": _S,
        "instruction": _S,
        "resolution_method": _S,
        "node_id": _I,
        "node_name": _S,
        "outcome": _S,
        "duration_s": _F,
        "vlm_ms": _F,
        "confirmed": _B,
        "confidence": _S,
        "confirmation_method": _S,
        "signature_type": _S,
        "anomalies": pl.List(_S),
        "file": _S,
        "line": _I,
        "session_id": _S,
    },
}
# M5 columns of the published JSONL; the parquet file adds the join keys after them.
M5_JOIN_KEYS = ("file", "line", "session_id")
