"""Real Nav2 route graphs (fixtures/nav2, Apache-2.0): bare graphs, metadata, env init, missions."""

from __future__ import annotations

import shutil
from pathlib import Path

import orjson
import pytest
import yaml

from sasctl.audit.validate import validate_paths
from sasctl.contract import build_manifest
from sasctl.env import Policy, Pose, euclidean, load_env
from sasctl.env.init import init_map
from sasctl.env.load import load_policy
from sasctl.errors import EnvError, UsageError
from sasctl.navigate.backends import BackendOptions
from sasctl.navigate.session import RunOptions, run_session
from sasctl.resolve.resolver import Resolver
from sasctl.vlm.prompt import confirmation_prompt, decision_prompt
from tests.conftest import FIXTURES, run_cli

NAV2 = FIXTURES / "nav2" / "graphs"
GRAPHS = sorted(p.name for p in NAV2.glob("*.geojson"))


def _raw(name: str) -> tuple[list[dict], list[dict]]:
    feats = orjson.loads((NAV2 / name).read_bytes())["features"]
    points = [f for f in feats if f["geometry"]["type"] == "Point"]
    return points, [f for f in feats if f["geometry"]["type"] != "Point"]


def _bare(tmp: Path, name: str) -> Path:
    d = tmp / Path(name).stem
    d.mkdir()
    shutil.copy(NAV2 / name, d / name)
    return d


def test_all_seven_graphs_are_here_with_their_licence() -> None:
    assert len(GRAPHS) == 7
    assert (FIXTURES / "nav2" / "LICENSE-Apache-2.0").read_text().startswith("\n") or (
        "Apache License" in (FIXTURES / "nav2" / "LICENSE-Apache-2.0").read_text()
    )


@pytest.mark.parametrize("name", GRAPHS)
def test_a_bare_graph_loads_resolves_and_runs_a_mission(name: str, tmp_path: Path) -> None:
    d = _bare(tmp_path, name)
    env = load_env(d)
    points, edges = _raw(name)
    assert len(env.nodes) == len(points) and len(env.edges) == len(edges)
    assert env.policy == Policy() and env.files.policy is None and env.files.pois is None
    assert (
        env.notes[0]
        == f"{d}: no POI file and no policy.yaml: using "
        + ("1 POIs from node metadata" if name == "sample_graph.geojson" else "no POIs")
        + " and the default policy"
    )
    # Nav2's cost is a score: every length is the distance between the edge's nodes.
    for e in env.edges:
        a, b = env.nodes[e.start], env.nodes[e.end]
        assert e.length == euclidean(a.x, a.y, b.x, b.y)
    first = edges[0]["properties"]
    start, goal = env.nodes[first["startid"]], first["endid"]
    res = Resolver(env).resolve(f"go to node {goal}")
    assert (res.node_id, res.method, res.step) == (goal, "L3a_deterministic", 1)
    if euclidean(start.x, start.y, env.nodes[goal].x, env.nodes[goal].y) > 50:
        # error_codes.geojson's only edge is 398 m long: allow it, as a site would.
        (d / "policy.yaml").write_text("safety:\n  max_goal_distance_m: 1000\n")
    logs = tmp_path / "logs"
    summary = run_session(
        RunOptions(
            platform_id="nav2-sim",
            logs_dir=logs,
            env_dir=d,
            robot=BackendOptions(start=Pose(start.x, start.y, 0.0), miss_prob=0.0, seed=3),
        ),
        [f"go to node {goal}"],
    )
    assert summary.outcomes == {"mission_complete": 1}
    report = validate_paths([logs])
    assert report.valid and sum(f.records["decision"] for f in report.files) == 1
    startup = orjson.loads(summary.log_path.read_text().splitlines()[1])
    assert startup["_type"] == "navigator_startup" and startup["route_graph_source"].endswith(name)


def test_turtlebot4_repeated_edge_ids_are_accepted_with_one_warning(tmp_path: Path) -> None:
    env = load_env(_bare(tmp_path, "turtlebot4_graph.geojson"))
    assert len(env.edges) == 78
    (note,) = [n for n in env.notes if "edge id(s) repeat" in n]
    assert "6 edge id(s) repeat: 10006 (2x), 10007 (2x), 10012 (2x)" in note
    assert "turtlebot4_graph.geojson" in note


def test_an_edge_id_equal_to_a_node_id_is_legal(tmp_path: Path) -> None:
    d = _bare(tmp_path, "sample_graph.geojson")
    doc = orjson.loads((d / "sample_graph.geojson").read_bytes())
    edge = next(f for f in doc["features"] if f["geometry"]["type"] != "Point")
    edge["properties"]["id"] = 3  # node 3 exists
    (d / "sample_graph.geojson").write_bytes(orjson.dumps(doc))
    env = load_env(d)
    assert any(e.id == 3 for e in env.edges) and 3 in env.nodes
    assert not [n for n in env.notes if "edge id(s) repeat" in n]


def test_edge_cost_is_a_score_not_metres(tmp_path: Path) -> None:
    env = load_env(_bare(tmp_path, "sample_graph.geojson"))
    e9 = next(e for e in env.edges if e.id == 9)  # cost 10.0 from node 0 (0,0) to node 1 (1,0)
    assert e9.cost == 10.0 and e9.length == pytest.approx(1.0)
    assert env.shortest_path(0, 1) == ([0, 1], pytest.approx(1.0))


def test_node_metadata_class_resolves_the_living_room(tmp_path: Path) -> None:
    env = load_env(_bare(tmp_path, "sample_graph.geojson"))
    assert env.nodes[0].classes == ("living_room",)
    (poi,) = env.pois
    assert (poi.class_name, poi.nearest_node_id, poi.source) == ("living_room", 0, "static")
    res = Resolver(env).resolve("go to the living room")
    assert (res.node_id, res.step) == (0, 5)
    assert env.node_type(0) == "POI" and env.node_type(1) == "junction"


def test_node_metadata_name_and_class_keys(tmp_path: Path) -> None:
    d = _bare(tmp_path, "sample_graph.geojson")
    doc = orjson.loads((d / "sample_graph.geojson").read_bytes())
    nodes = [f for f in doc["features"] if f["geometry"]["type"] == "Point"]
    nodes[4]["properties"]["metadata"] = {"name": "front_desk", "class": ["reception", "desk"]}
    (d / "sample_graph.geojson").write_bytes(orjson.dumps(doc))
    env = load_env(d)
    assert env.nodes[4].name == "front_desk" and env.nodes[4].classes == ("reception", "desk")
    r = Resolver(env)
    assert r.resolve("take me to the front desk").node_id == 4  # step 2, node name
    assert r.resolve("go to reception").node_id == 4  # step 5, class


def test_env_init_scaffolds_a_map_directory(tmp_path: Path) -> None:
    d = tmp_path / "site"
    written = init_map(NAV2 / "turtlebot3_graph.geojson", d)
    assert [p.name for p in written] == [
        "route_graph.geojson",
        "semantic_objects_static.geojson",
        "policy.yaml",
        "site.yaml",
    ]
    assert (d / "route_graph.geojson").read_bytes() == (
        NAV2 / "turtlebot3_graph.geojson"
    ).read_bytes()
    assert load_policy(d / "policy.yaml") == Policy()
    pois = orjson.loads((d / "semantic_objects_static.geojson").read_bytes())
    assert pois["features"] == [] and pois["example_feature"]["properties"]["nearest_node_id"] == 1
    env = load_env(d)
    assert env.notes == () and env.pois == () and len(env.nodes) == 20
    # the example, once copied into features, is a valid POI
    pois["features"] = [pois.pop("example_feature")]
    (d / "semantic_objects_static.geojson").write_bytes(orjson.dumps(pois))
    env = load_env(d)
    assert Resolver(env).resolve("go to the kitchen").node_id == 1
    with pytest.raises(UsageError, match="not an empty directory"):
        init_map(NAV2 / "turtlebot3_graph.geojson", d)
    assert yaml.safe_load((d / "site.yaml").read_text())["robot"] == "the robot"


def test_env_init_cli(tmp_path: Path) -> None:
    res = run_cli("env", "init", str(NAV2 / "aws_graph.geojson"), str(tmp_path / "aws"))
    assert res.returncode == 0, res.stderr
    assert "40 nodes, 84 edges, 0 POIs" in res.stdout
    res = run_cli("env", "init", str(tmp_path / "nope.geojson"), str(tmp_path / "x"))
    assert res.returncode == 2 and "no such graph file" in res.stderr


def test_the_prompt_describes_the_site_of_the_map(tmp_path: Path) -> None:
    d = _bare(tmp_path, "sample_graph.geojson")
    generic = decision_prompt("go somewhere", build_manifest(load_env(d)), Pose(0, 0, 0))
    assert "SAIM Xplorer" not in generic and "corridor" not in generic
    assert generic.startswith("You are the navigation brain of the robot, ")
    (d / "site.yaml").write_text(
        "robot: TurtleBot 4\ndescription: a mobile base mapping a depot\nsegments: aisles\n"
    )
    m = build_manifest(load_env(d))
    assert decision_prompt("go", m, Pose(0, 0, 0)).splitlines()[0] == (
        "You are the navigation brain of TurtleBot 4, a mobile base mapping a depot."
    )
    assert "joins 2 aisles" in confirmation_prompt(m, 0, "none", [], [1, 3])
    (d / "site.yaml").write_text("robot: [1]\n")
    with pytest.raises(EnvError, match=r"site\.yaml: robot"):
        load_env(d)
