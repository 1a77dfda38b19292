"""The environment: bundled FIIR corridor, a user's map, broken maps rejected clearly."""

from __future__ import annotations

import itertools
import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sasctl.env import default_env, load_env
from sasctl.env.world import default_env_files
from sasctl.errors import EnvError
from tests.conftest import FIXTURES, run_cli

TINY = FIXTURES / "env" / "tiny"


def test_fiir_corridor_matches_the_paper() -> None:
    e = default_env()
    assert len(e.nodes) == 24 and len(e.edges) == 60 and len(e.pois) == 18
    assert e.classes() == {
        "potted plant": 5,
        "laboratory": 4,
        "restroom": 2,
        "emergency_exit": 2,
        "window": 2,
        "fire hydrant": 1,
        "radiator": 1,
        "chair": 1,
    }
    sigs = [p.visual_signature_type for p in e.pois]
    assert (sigs.count("landmark"), sigs.count("none"), sigs.count("contextual")) == (15, 2, 1)
    assert e.nodes[5].name == "cb204" and (e.nodes[5].x, e.nodes[5].y) == (2.2, 4.8)
    assert e.policy.max_goal_distance_m == 50.0 and "ComputeRoute" in e.policy.allowed_actions
    assert e.policy.pose_confirmation_radius_m == 1.5 and e.policy.m3_jaccard_threshold == 0.6
    p = e.policy.promotion
    assert (p.min_frequency, p.min_consistency, p.min_l3b) == (3, 0.8, 1)
    assert {n.id for n in e.nodes.values() if e.node_type(n.id) == "POI"} == {
        0,
        1,
        2,
        4,
        5,
        8,
        9,
        13,
        14,
        15,
        19,
        20,
        21,
        22,
        23,
    }


def test_shortest_path_uses_edge_length_when_cost_is_zero() -> None:
    e = default_env()
    path, length = e.shortest_path(0, 5)
    assert path[0] == 0 and path[-1] == 5
    legs = sum(e.distance(e.nodes[a].x, e.nodes[a].y, b) for a, b in itertools.pairwise(path))
    assert length == pytest.approx(legs)
    assert e.shortest_path(5, 5) == ([5], 0.0)
    assert e.nearest_node(2.3, 4.7) == 5


def test_a_users_map_with_its_own_tunables() -> None:
    e = load_env(TINY)
    assert len(e.nodes) == 3 and e.policy.m3_jaccard_threshold == 0.7
    assert e.policy.promotion.min_frequency == 4 and e.policy.pose_confirmation_radius_m == 1.0
    assert e.shortest_path(0, 2) == ([0, 1, 2], 80.0)
    res = run_cli("env", "check", "--env", str(TINY))
    assert res.returncode == 0 and "3 nodes, 4 edges, 3 POIs in 3 classes" in res.stdout


def _copy_fiir(tmp: Path) -> Path:
    f = default_env_files()
    for src in (f.graph, f.pois, f.policy):
        shutil.copy(src, tmp / src.name)
    return tmp


def _edit(name: str, fn: Callable[[dict[str, Any]], None]) -> Callable[[Path], None]:
    def apply(d: Path) -> None:
        doc = json.loads((d / name).read_text())
        fn(doc)
        (d / name).write_text(json.dumps(doc))

    return apply


def _edge_to_missing(doc: dict[str, Any]) -> None:
    next(f for f in doc["features"] if f["geometry"]["type"] == "MultiLineString")["properties"][
        "endid"
    ] = 99


def _dup_node(doc: dict[str, Any]) -> None:
    doc["features"][1]["properties"]["id"] = 0


def _negative_cost(doc: dict[str, Any]) -> None:
    next(f for f in doc["features"] if f["geometry"]["type"] == "MultiLineString")["properties"][
        "cost"
    ] = -2.5


def _text_coord(doc: dict[str, Any]) -> None:
    doc["features"][3]["geometry"]["coordinates"] = ["0.5", 4.8]


def _poi_bad_node(doc: dict[str, Any]) -> None:
    doc["features"][2]["properties"]["nearest_node_id"] = 42


def _poi_dup(doc: dict[str, Any]) -> None:
    doc["features"][1]["properties"]["obj_id"] = "restroom_men"


def _poi_nan(doc: dict[str, Any]) -> None:
    doc["features"][0]["geometry"]["coordinates"] = [None, 0.0]


GRAPH = "route_graph.geojson"
POIS = "semantic_objects_static.geojson"
BROKEN_MAPS: dict[str, tuple[Callable[[Path], None], str, str]] = {
    "edge to a missing node": (_edit(GRAPH, _edge_to_missing), GRAPH, "refers to missing node 99"),
    "duplicate node id": (_edit(GRAPH, _dup_node), GRAPH, "duplicate node id 0"),
    "negative edge cost": (_edit(GRAPH, _negative_cost), GRAPH, "edge 100 has negative cost -2.5"),
    "non-numeric coordinate": (_edit(GRAPH, _text_coord), GRAPH, "features[3].coordinates[0]"),
    "POI names a missing node": (
        _edit(POIS, _poi_bad_node),
        POIS,
        "nearest_node_id 42, which is not a node",
    ),
    "duplicate obj_id": (_edit(POIS, _poi_dup), POIS, "duplicate obj_id 'restroom_men'"),
    "null POI coordinate": (_edit(POIS, _poi_nan), POIS, "is not a finite number"),
    "policy limit is text": (
        lambda d: (d / "policy.yaml").write_text("safety:\n  max_goal_distance_m: far\n"),
        "policy.yaml",
        "safety.max_goal_distance_m",
    ),
    "Jaccard threshold above 1": (
        lambda d: (d / "policy.yaml").write_text("tunables:\n  m3_jaccard_threshold: 5\n"),
        "policy.yaml",
        "tunables.m3_jaccard_threshold: 5.0 must be in (0, 1]",
    ),
    "promotion without an L3b resolution": (
        lambda d: (d / "policy.yaml").write_text("tunables:\n  promotion:\n    min_l3b: 0\n"),
        "policy.yaml",
        "tunables.promotion.min_l3b: 0 must be at least 1",
    ),
    "policy is not YAML": (
        lambda d: (d / "policy.yaml").write_text("a: [1,\n"),
        "policy.yaml",
        "not valid YAML",
    ),
    "graph is not JSON": (lambda d: (d / GRAPH).write_text("{"), GRAPH, "not valid JSON"),
}


@pytest.mark.parametrize("case", sorted(BROKEN_MAPS))
def test_broken_maps_are_rejected_with_file_and_field(case: str, tmp_path: Path) -> None:
    breaker, fname, needle = BROKEN_MAPS[case]
    d = _copy_fiir(tmp_path)
    breaker(d)
    with pytest.raises(EnvError) as err:
        load_env(d)
    msg = str(err.value)
    assert needle in msg and fname in msg and "\n" not in msg
    res = run_cli("env", "check", "--env", str(d))
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr


def test_env_show_json_lists_classes() -> None:
    res = run_cli("env", "show", "--format", "json")
    assert res.returncode == 0
    doc = json.loads(res.stdout)
    assert (
        doc["edges"] == 60 and len(doc["nodes"]) == 24 and doc["pois_by_class"]["potted plant"] == 5
    )


def test_fiir_without_its_poi_file_loads_with_one_note(tmp_path: Path) -> None:
    # Nav2 accepts a graph alone; so does sasctl, and says what it assumed.
    d = _copy_fiir(tmp_path)
    (d / POIS).unlink()
    e = load_env(d)
    assert e.pois == () and len(e.nodes) == 24
    assert e.notes == (f"{d}: no POI file: using no POIs",)
    res = run_cli("env", "check", str(d))
    assert res.returncode == 0 and "warning: " + e.notes[0] in res.stderr


def test_with_objects_keeps_the_site_and_notes_and_drops_the_cache_key() -> None:
    from dataclasses import replace

    from sasctl.env.model import Site

    env = replace(default_env(), site=Site(robot="R2"), notes=("a note",), content_key="k")
    extra = (env.pois[0],)
    live = env.with_objects(extra)
    assert live.pois == env.pois + extra
    assert (live.site, live.notes, live.content_key) == (Site(robot="R2"), ("a note",), None)
    assert live.site.header.startswith("You are the navigation brain of R2")
