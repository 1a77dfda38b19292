"""M4 platform capabilities (§5.2): each platform's latest navigator_startup, plus the POI file."""

from __future__ import annotations

from collections import Counter
from typing import Any

import polars as pl

from sasctl.env import Environment
from sasctl.extract.files import PLATFORM_ID


def _poi_counts(env: Environment) -> dict[str, Any]:
    return {
        "static_objects_count": len(env.pois),
        "pois_classified_count": sum(1 for p in env.pois if p.visual_signature_type),
        "signature_distribution": dict(Counter(p.visual_signature_type for p in env.pois)),
        "category_distribution": dict(Counter(p.category for p in env.pois)),
    }


def extract_m4(
    startups: pl.DataFrame, env: Environment, platforms: tuple[str, ...] | None
) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """Capability record per platform (named ones, or all seen) and warnings."""
    latest = (
        startups.filter(pl.col("platform_id").is_not_null())
        .sort(["timestamp", "file", "line"], nulls_last=True)
        .group_by("platform_id", maintain_order=True)
        .last()
    )
    seen = {r["platform_id"]: r for r in latest.iter_rows(named=True)}
    wanted = sorted(platforms) if platforms is not None else sorted(seen)
    warnings: list[str] = []
    records: dict[str, dict[str, Any]] = {}
    pois = _poi_counts(env)
    for p in wanted:
        s = seen.get(p)
        if s is None:
            warnings.append(f"platform {p}: no navigator_startup record in the logs, no M4 file")
            continue
        if not PLATFORM_ID.match(p):
            warnings.append(f"platform {p!r}: not a valid platform id, no M4 file")
            continue
        records[p] = {
            "platform": p,
            "navigator_version": s["version"],
            "audit_schema_version": s["schema_version"],
            "vlm_model": s["vlm_model"],
            "pose_based_radius_m": s["pose_based_radius_m"],
            "context_server": s["context_server"],
            **pois,
            "memory_loaded": s["memory_loaded"],
            "m3_preferences_count": s["m3_preferences_count"],
            "last_startup": s["timestamp"],
        }
    return records, warnings
