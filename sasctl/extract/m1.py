"""M1 environment (§5.2): visit statistics of every static POI, from the decisions at its node."""

from __future__ import annotations

from typing import Any

import polars as pl

from sasctl.env import Environment
from sasctl.extract.frame import rounded

UNRELIABLE_BELOW = 2  # POIs with fewer visits are marked unreliable
# Confirmation confidence as a number: HIGH 1, MEDIUM 0.5, LOW or none 0. The mean is labelled
# HIGH above 0.5, else LOW; this reproduces every label of the published M1 from its M5.
SCORE = {"HIGH": 1.0, "MEDIUM": 0.5}
HIGH_ABOVE = 0.5


def confidence_score() -> pl.Expr:
    """Per-decision confidence score (nulls and unknown labels score 0)."""
    c = pl.col("confirmation_confidence")
    return pl.when(c == "HIGH").then(SCORE["HIGH"]).when(c == "MEDIUM").then(SCORE["MEDIUM"])


def confidence_label(score: float | None) -> str | None:
    """`mean_confidence` of M1: HIGH or LOW from the mean score, None without visits."""
    if score is None:
        return None
    return "HIGH" if score > HIGH_ABOVE else "LOW"


def _per_node(d: pl.DataFrame) -> dict[int, dict[str, Any]]:
    stats = (
        d.filter(pl.col("node_id").is_not_null())
        .group_by("node_id")
        .agg(
            visits=pl.len(),
            confirmed=pl.col("confirmed").eq_missing(True).sum(),
            nav=pl.col("nav_total_s").filter(pl.col("nav_total_s") > 0).mean(),
            score=confidence_score().fill_null(0.0).mean(),
            last=pl.col("timestamp").max(),
            n_pose=pl.col("end_x").is_not_null().and_(pl.col("end_y").is_not_null()).sum(),
            mean_x=pl.col("end_x").filter(pl.col("end_y").is_not_null()).mean(),
            mean_y=pl.col("end_y").filter(pl.col("end_x").is_not_null()).mean(),
            sd_x=pl.col("end_x").filter(pl.col("end_y").is_not_null()).std(ddof=0),
            sd_y=pl.col("end_y").filter(pl.col("end_x").is_not_null()).std(ddof=0),
        )
    )
    return {r["node_id"]: r for r in stats.iter_rows(named=True)}


def _per_platform(d: pl.DataFrame) -> dict[int, dict[str, tuple[int, int]]]:
    rows = (
        d.filter(pl.col("node_id").is_not_null())
        .group_by("node_id", "platform")
        .agg(visits=pl.len(), confirmed=pl.col("confirmed").eq_missing(True).sum())
        .sort("node_id", "platform")
    )
    out: dict[int, dict[str, tuple[int, int]]] = {}
    for node, platform, visits, confirmed in rows.iter_rows():
        out.setdefault(node, {})[platform] = (visits, confirmed)
    return out


def _positions(s: dict[str, Any] | None) -> dict[str, Any]:
    """Where the robot stopped on its visits (end poses); {} when none was logged."""
    if not s or not s["n_pose"]:
        return {}
    return {
        "n": s["n_pose"],
        "mean_x": rounded(s["mean_x"], 3),
        "mean_y": rounded(s["mean_y"], 3),
        "sd_x": rounded(s["sd_x"], 3),
        "sd_y": rounded(s["sd_y"], 3),
    }


def extract_m1(d: pl.DataFrame, env: Environment, by_platform: bool) -> list[dict[str, Any]]:
    """One record per static POI, in the POI file's order."""
    nodes = _per_node(d)
    platforms = _per_platform(d) if by_platform else {}
    records: list[dict[str, Any]] = []
    for poi in env.pois:
        s = nodes.get(poi.nearest_node_id)
        visits = s["visits"] if s else 0
        rec: dict[str, Any] = {
            "obj_id": poi.obj_id,
            "class_name": poi.class_name,
            "category": poi.category,
            "visual_signature_type": poi.visual_signature_type,
            "nearest_node_id": poi.nearest_node_id,
            "coordinates": [poi.x, poi.y],
            "attributes": poi.attributes,
            "visit_count": visits,
            "success_rate": rounded(s["confirmed"] / visits) if s else None,
            "mean_nav_time_s": rounded(s["nav"]) if s else None,
            "mean_confidence": confidence_label(s["score"]) if s else None,
            "position_distribution": _positions(s),
            "last_observed": s["last"] if s else None,
            "unreliable": visits < UNRELIABLE_BELOW,
        }
        if by_platform:
            per = platforms.get(poi.nearest_node_id, {})
            rec["visit_count_by_platform"] = {p: v for p, (v, _) in per.items()}
            rec["success_rate_by_platform"] = {p: rounded(c / v) for p, (v, c) in per.items()}
        records.append(rec)
    return records
