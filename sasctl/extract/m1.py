"""M1 environment (§5.2): visit statistics of every static POI, from the decisions at its node."""

from __future__ import annotations

from typing import Any

import polars as pl

from sasctl.env import Environment
from sasctl.extract.frame import Frame, collect, mean_of, micros, rounded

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


def _driven() -> pl.Expr:
    # when/then rather than a filter inside the aggregation: the streaming engine runs this
    # group-by natively (a filter in `agg` made it collect the columns first).
    return pl.when(pl.col("nav_total_s") > 0).then(pl.col("nav_total_s"))


def _per_node(d: pl.LazyFrame) -> pl.LazyFrame:
    return (
        d.filter(pl.col("node_id").is_not_null())
        .group_by("node_id")
        .agg(
            visits=pl.len(),
            confirmed=pl.col("confirmed").eq_missing(True).sum(),
            nav_us=micros(_driven()).sum(),
            nav_n=_driven().count(),
            score=confidence_score().fill_null(0.0).mean(),
            last=pl.col("timestamp").max(),
        )
    )


def _per_platform(d: pl.LazyFrame) -> pl.LazyFrame:
    return (
        d.filter(pl.col("node_id").is_not_null())
        .group_by("node_id", "platform")
        .agg(visits=pl.len(), confirmed=pl.col("confirmed").eq_missing(True).sum())
    )


def _platforms(rows: pl.DataFrame) -> dict[int, dict[str, tuple[int, int]]]:
    out: dict[int, dict[str, tuple[int, int]]] = {}
    for node, platform, visits, confirmed in rows.sort("node_id", "platform").iter_rows():
        out.setdefault(node, {})[platform] = (visits, confirmed)
    return out


def _sightings(d: pl.LazyFrame) -> pl.LazyFrame:
    """(node_id, label, position, n): objects the confirmation VLM saw on visits to each node."""
    return (
        d.filter(pl.col("node_id").is_not_null())
        .select("node_id", "identified_objects")
        .explode("identified_objects")
        .unnest("identified_objects")
        .filter(pl.col("label").is_not_null() & pl.col("position").is_not_null())
        .with_columns(pl.col("label").str.to_lowercase().str.strip_chars())
        .filter(pl.col("label") != "")
        .group_by("node_id", "label", "position")
        .len("n")
    )


def _positions(sightings: pl.DataFrame, node: int, class_name: str) -> dict[str, int]:
    """Where in the frame this POI's kind of object was seen: position -> count.

    An object counts for a POI when its label is part of the POI's class name ("plant" and
    "pot" for a "potted plant", "lab" for a "laboratory"); fitted to the published M1, whose
    distributions this reproduces from the public session-A logs.
    """
    cls = class_name.lower()
    out: dict[str, int] = {}
    for label, position, n in (
        sightings.filter(pl.col("node_id") == node).select("label", "position", "n").iter_rows()
    ):
        if label in cls:
            out[position] = out.get(position, 0) + n
    return out


def extract_m1(d: Frame, env: Environment, by_platform: bool) -> list[dict[str, Any]]:
    """One record per static POI, in the POI file's order."""
    d = d.lazy()
    per_node, seen, per_platform = collect(_per_node(d), _sightings(d), _per_platform(d))
    nodes = {r["node_id"]: r for r in per_node.iter_rows(named=True)}
    sightings = seen.sort("node_id", "label", "position")
    platforms = _platforms(per_platform) if by_platform else {}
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
            "mean_nav_time_s": rounded(mean_of(s["nav_us"], s["nav_n"])) if s else None,
            "mean_confidence": confidence_label(s["score"]) if s else None,
            "position_distribution": _positions(sightings, poi.nearest_node_id, poi.class_name),
            "last_observed": s["last"] if s else None,
            "unreliable": visits < UNRELIABLE_BELOW,
        }
        if by_platform:
            per = platforms.get(poi.nearest_node_id, {})
            rec["visit_count_by_platform"] = {p: v for p, (v, _) in per.items()}
            rec["success_rate_by_platform"] = {p: rounded(c / v) for p, (v, c) in per.items()}
        records.append(rec)
    return records
