"""`sasctl env init GRAPH DIR`: a map directory for a user's own building, from a Nav2 graph."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import orjson

from sasctl.env.load import load_graph
from sasctl.env.model import Policy, Site
from sasctl.env.world import POLICY_NAME, SITE_NAME
from sasctl.errors import UsageError
from sasctl.fileio import write_atomic

GRAPH_NAME = "route_graph.geojson"
POIS_NAME = "semantic_objects_static.geojson"


def _yaml_list(items: tuple[str, ...]) -> str:
    return "".join(f"  - {i}\n" for i in items)


def policy_text(p: Policy) -> str:
    """policy.yaml holding every default, commented, so a user edits values rather than keys."""
    promo = p.promotion
    return (
        "# Executive-contract safety policy (sasctl env init). Every value is the default.\n"
        "# Nav2 actions the robot may execute\n"
        f"allowed_actions:\n{_yaml_list(p.allowed_actions)}"
        "# Node types accepted as navigation targets\n"
        f"allowed_node_types:\n{_yaml_list(p.allowed_node_types)}"
        "velocity_bounds:\n"
        f"  linear_max_ms: {p.linear_max_ms}\n"
        f"  angular_max_rads: {p.angular_max_rads}\n"
        "safety:\n"
        f"  require_node_exists: {str(p.require_node_exists).lower()}\n"
        f"  require_action_in_allowlist: {str(p.require_action_in_allowlist).lower()}\n"
        f"  block_navigation_during_spin: {str(p.block_navigation_during_spin).lower()}\n"
        "  # Block a goal farther than this from the robot (catches VLM hallucinations)\n"
        f"  max_goal_distance_m: {p.max_goal_distance_m}\n"
        "# The paper's fixed values, tunable per site\n"
        "tunables:\n"
        f"  pose_confirmation_radius_m: {p.pose_confirmation_radius_m}\n"
        f"  m3_jaccard_threshold: {p.m3_jaccard_threshold}\n"
        "  promotion:\n"
        f"    min_frequency: {promo.min_frequency}\n"
        f"    min_consistency: {promo.min_consistency}\n"
        f"    min_l3b: {promo.min_l3b}\n"
    )


def site_text(s: Site) -> str:
    """site.yaml: how the L3b prompts name the robot and describe the site."""
    body = "".join(f"{f.name}: {orjson.dumps(getattr(s, f.name)).decode()}\n" for f in fields(Site))
    return (
        "# How the L3b prompts describe this robot and site (sasctl env init).\n"
        "# The decision prompt opens: You are the navigation brain of <robot>, <description>.\n"
        "# <segments> names the graph's edges in the confirmation prompt.\n" + body
    )


def pois_doc(example_node: int, x: float, y: float) -> bytes:
    """An empty POI FeatureCollection carrying one example feature (a GeoJSON foreign member)."""
    example = {
        "type": "Feature",
        "properties": {
            "obj_id": "kitchen_1",
            "class_name": "kitchen",
            "nearest_node_id": example_node,
            "visual_signature_type": "none",
            "category": "room",
            "attributes": {"use": "coffee break"},
            "source": "manual",
        },
        "geometry": {"type": "Point", "coordinates": [x, y]},
    }
    doc = {
        "type": "FeatureCollection",
        "//": (
            "Static POIs, one Point feature each in `features`. `example_feature` is ignored: "
            "copy it into `features` and edit it; nearest_node_id must be a node of "
            f"{GRAPH_NAME}. visual_signature_type: none (pose-confirmed), landmark or contextual."
        ),
        "example_feature": example,
        "features": [],
    }
    return orjson.dumps(doc, option=orjson.OPT_INDENT_2) + b"\n"


def init_map(graph: Path, directory: Path) -> list[Path]:
    """Write graph, POI file, policy and site description into a new map directory."""
    if not graph.is_file():
        raise UsageError(f"{graph}: no such graph file")
    nodes, _, _ = load_graph(graph)  # refuse a graph the map could not load
    if directory.exists() and (not directory.is_dir() or any(directory.iterdir())):
        raise UsageError(f"{directory}: exists and is not an empty directory; choose a new one")
    directory.mkdir(parents=True, exist_ok=True)
    first = nodes[min(nodes)]
    written = {
        GRAPH_NAME: graph.read_bytes(),
        POIS_NAME: pois_doc(first.id, first.x, first.y),
        POLICY_NAME: policy_text(Policy()).encode(),
        SITE_NAME: site_text(Site()).encode(),
    }
    for name, data in written.items():
        write_atomic(directory / name, data)
    return [directory / n for n in written]
