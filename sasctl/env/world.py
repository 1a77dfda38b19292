"""The Environment: graph + POIs + policy, with shortest paths and distances."""

from __future__ import annotations

import hashlib
import heapq
from collections import Counter
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path

from sasctl.env.load import load_graph, load_pois, load_policy
from sasctl.env.model import Edge, Node, Poi, Policy, euclidean
from sasctl.errors import EnvError

GRAPH_GLOB = ("route_graph*.geojson", "*graph*.geojson")
POI_GLOB = ("semantic_objects_static*.geojson", "semantic_objects*.geojson", "*poi*.geojson")
POLICY_NAME = "policy.yaml"


@dataclass(frozen=True, slots=True)
class EnvFiles:
    """The three files an environment is made of."""

    graph: Path
    pois: Path
    policy: Path


@dataclass(frozen=True)
class Environment:
    """The robot's world. Built once; resolver, contract and extractor read it."""

    files: EnvFiles
    nodes: dict[int, Node]
    edges: tuple[Edge, ...]
    pois: tuple[Poi, ...]
    policy: Policy
    _adj: dict[int, list[tuple[int, float]]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        for e in self.edges:
            self._adj.setdefault(e.start, []).append((e.end, e.length))

    def node_type(self, node_id: int) -> str:
        """'POI' when a static object names this node as nearest, else 'junction'."""
        return "POI" if any(p.nearest_node_id == node_id for p in self.pois) else "junction"

    def distance(self, x: float, y: float, node_id: int) -> float:
        """Euclidean distance from a position to a node."""
        n = self.nodes[node_id]
        return euclidean(x, y, n.x, n.y)

    def nearest_node(self, x: float, y: float) -> int:
        """The node closest to a position (ties: lowest id)."""
        return min(self.nodes, key=lambda nid: (self.distance(x, y, nid), nid))

    def shortest_path(self, start: int, goal: int) -> tuple[list[int], float]:
        """Dijkstra over directed edges: node ids from start to goal and the length in metres."""
        if start not in self.nodes or goal not in self.nodes:
            raise EnvError(f"no such node: {start if start not in self.nodes else goal}")
        dist = {start: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, start)]
        while heap:
            d, u = heapq.heappop(heap)
            if u == goal:
                break
            if d > dist.get(u, float("inf")):
                continue
            for v, w in self._adj.get(u, ()):
                nd = d + w
                if nd < dist.get(v, float("inf")):
                    dist[v] = nd
                    prev[v] = u
                    heapq.heappush(heap, (nd, v))
        if goal not in dist:
            raise EnvError(f"node {goal} is not reachable from node {start} over the route graph")
        path = [goal]
        while path[-1] != start:
            path.append(prev[path[-1]])
        return path[::-1], dist[goal]

    def with_objects(self, objects: tuple[Poi, ...]) -> Environment:
        """The same world with live objects beside the static POIs (the v4.8 admitted ones)."""
        return Environment(self.files, self.nodes, self.edges, self.pois + objects, self.policy)

    def classes(self) -> Counter[str]:
        """POI count by class name."""
        return Counter(p.class_name for p in self.pois)

    def md5(self) -> dict[str, str]:
        """MD5 of the POI GeoJSON and the route graph, as 2.1 startup records carry them."""
        return {
            "geojson_md5": hashlib.md5(self.files.pois.read_bytes()).hexdigest(),
            "route_graph_md5": hashlib.md5(self.files.graph.read_bytes()).hexdigest(),
        }


def _find(directory: Path, patterns: tuple[str, ...], what: str) -> Path:
    for pat in patterns:
        hits = sorted(directory.glob(pat))
        if hits:
            return hits[0]
    raise EnvError(f"{directory}: no {what} file (looked for {', '.join(patterns)})")


def env_files(directory: Path) -> EnvFiles:
    """Locate route graph, POI file and policy inside an environment directory."""
    if not directory.is_dir():
        raise EnvError(
            f"{directory}: not a directory "
            "(an environment is route_graph.geojson + POIs + policy.yaml)"
        )
    pois = _find(directory, POI_GLOB, "POI GeoJSON")
    graph = next((p for pat in GRAPH_GLOB for p in sorted(directory.glob(pat)) if p != pois), None)
    if graph is None:
        raise EnvError(f"{directory}: no route graph file (looked for {', '.join(GRAPH_GLOB)})")
    policy = directory / POLICY_NAME
    if not policy.is_file():
        raise EnvError(f"{directory}: no {POLICY_NAME}")
    return EnvFiles(graph=graph, pois=pois, policy=policy)


def load_env(directory: Path | None = None) -> Environment:
    """Load an environment directory; `None` is the bundled FIIR corridor."""
    files = env_files(directory) if directory is not None else default_env_files()
    nodes, edges = load_graph(files.graph)
    pois = load_pois(files.pois, nodes)
    return Environment(files, nodes, tuple(edges), tuple(pois), load_policy(files.policy))


def default_env_files() -> EnvFiles:
    """The FIIR corridor shipped as package data."""
    root = Path(str(resources.files("sasctl.env") / "data" / "fiir"))
    return EnvFiles(
        root / "route_graph.geojson", root / "semantic_objects_static.geojson", root / "policy.yaml"
    )


@cache
def default_env() -> Environment:
    """The FIIR corridor, loaded once per process."""
    return load_env(None)
