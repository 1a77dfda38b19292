"""Render an Environment."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sasctl.env import Environment
from sasctl.render import Format, json_text, out, print_rows


def env_summary(e: Environment) -> dict[str, Any]:
    """Nodes, edges, POIs by class and the policy, as plain data."""
    return {
        "files": {
            "graph": str(e.files.graph),
            "pois": None if e.files.pois is None else str(e.files.pois),
            "policy": None if e.files.policy is None else str(e.files.policy),
            "site": None if e.files.site is None else str(e.files.site),
        },
        "notes": list(e.notes),
        "nodes": [
            {"id": n.id, "name": n.name, "x": n.x, "y": n.y, "type": e.node_type(n.id)}
            for n in sorted(e.nodes.values(), key=lambda n: n.id)
        ],
        "edges": len(e.edges),
        "pois_by_class": dict(sorted(e.classes().items())),
        "pois": [
            {
                "obj_id": p.obj_id,
                "class_name": p.class_name,
                "nearest_node_id": p.nearest_node_id,
                "visual_signature_type": p.visual_signature_type,
                "category": p.category,
            }
            for p in e.pois
        ],
        "policy": {
            "allowed_actions": list(e.policy.allowed_actions),
            "max_goal_distance_m": e.policy.max_goal_distance_m,
            "pose_confirmation_radius_m": e.policy.pose_confirmation_radius_m,
            "m3_jaccard_threshold": e.policy.m3_jaccard_threshold,
        },
    }


# A terminal table lists every node up to 2 x LISTED, beyond that the first and the last LISTED
# (a fleet map's 100,000 rows take a minute to draw and nobody reads them); csv, md and json
# list them all.
LISTED = 100


def _listed(rows: list[dict[str, Any]], fmt: Format) -> list[dict[str, Any]]:
    if fmt is not Format.table or len(rows) <= 2 * LISTED:
        return rows
    more = {"id": "…", "name": f"{len(rows) - 2 * LISTED:,} more", "x": "", "y": "", "type": ""}
    return [*rows[:LISTED], more, *rows[-LISTED:]]


def show_env(e: Environment, fmt: Format) -> None:
    """Print the environment summary."""
    s = env_summary(e)
    if fmt is Format.json:
        out(json_text(s))
        return
    print_rows(
        _listed(s["nodes"], fmt), ["id", "name", "x", "y", "type"], fmt,
        title=f"{len(s['nodes'])} nodes",
    )  # fmt: skip
    by_class = [{"class": k, "count": v} for k, v in s["pois_by_class"].items()]
    print_rows(
        by_class, ["class", "count"], fmt, title=f"{len(e.pois)} POIs in {len(by_class)} classes"
    )
    out(
        f"{len(s['nodes'])} nodes, {s['edges']} directed edges, {len(e.pois)} POIs; "
        f"policy: {', '.join(e.policy.allowed_actions)}; "
        f"max goal distance {e.policy.max_goal_distance_m} m"
    )


def show_check(where: Path | None, e: Environment, fmt: Format) -> None:
    """`env check`: one line (or one JSON object) saying the map loads, and how big it is."""
    name = str(where) if where is not None else "bundled FIIR corridor"
    summary = {
        "env": name,
        "ok": True,
        "nodes": len(e.nodes),
        "edges": len(e.edges),
        "pois": len(e.pois),
        "classes": len(e.classes()),
    }
    if fmt is Format.json:
        out(json_text(summary))
        return
    out(
        f"{name}: ok: {len(e.nodes)} nodes, {len(e.edges)} edges, "
        f"{len(e.pois)} POIs in {len(e.classes())} classes"
    )
