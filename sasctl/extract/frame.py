"""The decision frame as the extractors want it: the columns they use, in a stable order."""

from __future__ import annotations

import polars as pl

UNKNOWN_PLATFORM = "unknown"

# Every column any extractor reads; the reader documents them (sasctl/audit/columns.py).
USED = [
    "file",
    "line",
    "session_id",
    "platform_id",
    "seq",
    "timestamp",
    "instruction",
    "resolution_method",
    "node_id",
    "node_name",
    "nav_outcome",
    "reroute_count",
    "allowed",
    "vlm_ms",
    "nav_total_s",
    "confirmation_method",
    "signature_type",
    "confirmed",
    "confirmation_confidence",
    "scene_context",
    "confirmation_parse_status",
    "vlm_parse_status",
    "identified_objects",
]


def prepare(decisions: pl.DataFrame) -> pl.DataFrame:
    """Used columns, `platform` (null -> "unknown"), sorted by time then file and line."""
    return (
        decisions.select(USED)
        .with_columns(platform=pl.col("platform_id").fill_null(UNKNOWN_PLATFORM))
        .sort(["timestamp", "file", "line"], nulls_last=True, maintain_order=True)
    )


def rounded(value: float | None, digits: int = 2) -> float | None:
    """Round for the memory files (the published files carry two decimals); None stays None."""
    return None if value is None else round(value, digits)
