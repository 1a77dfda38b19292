"""The Environment: graph + POIs + policy, with shortest paths and distances."""

from __future__ import annotations

import heapq
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cache, cached_property
from pathlib import Path

from sasctl.env.load import BUNDLED, load_map, load_policy, load_site
from sasctl.env.model import Edge, EdgeRows, Node, Poi, Policy, Site, euclidean
from sasctl.errors import EnvError

# Any other GeoJSON last: Nav2's own test graphs have names such as error_codes.geojson.
GRAPH_GLOB = ("route_graph*.geojson", "*graph*.geojson", "*.geojson")
POI_GLOB = ("semantic_objects_static*.geojson", "semantic_objects*.geojson", "*poi*.geojson")
POLICY_NAME = "policy.yaml"
SITE_NAME = "site.yaml"
# The MD5 a startup record carries for a map without a POI file: that of zero bytes.
# (a constant, so that loading a map needs no hashlib: tests check it is md5(b"")).
EMPTY_MD5 = "d41d8cd98f00b204e9800998ecf8427e"
# POIs made from route-graph node metadata: surveyed with the map, so static.
METADATA_SOURCE = "static"
METADATA_CATEGORY = "route_graph_metadata"


@dataclass(frozen=True, slots=True)
class EnvFiles:
    """The files an environment is made of; only the graph is required."""

    graph: Path
    pois: Path | None
    policy: Path | None
    site: Path | None = None


@dataclass(frozen=True)
class Environment:
    """The robot's world. Built once; resolver, contract and extractor read it."""

    files: EnvFiles
    nodes: dict[int, Node]
    edges: Sequence[Edge]  # a fleet map's are built on first use (`EdgeRows`)
    pois: tuple[Poi, ...]
    policy: Policy
    site: Site = field(default_factory=Site)
    notes: tuple[str, ...] = ()  # what the loader accepted but a user should know
    # The sha256 a fleet-sized map is cached under (`env.load.load_map`): indexes built from
    # this world may be cached under it too. None for small maps and derived worlds.
    content_key: str | None = None

    @cached_property
    def _adj(self) -> dict[int, list[tuple[int, float]]]:
        # Built on the first path query: resolving never needs it, and on a fleet map it is
        # 250,000 appends.
        adj: dict[int, list[tuple[int, float]]] = {}
        for e in self.edges:
            adj.setdefault(e.start, []).append((e.end, e.length))
        return adj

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
        """The same world with live objects beside the static POIs (the v4.8 admitted ones):
        site description and loader notes kept, no cache key (a derived world)."""
        return replace(self, pois=self.pois + objects, content_key=None)

    def classes(self) -> Counter[str]:
        """POI count by class name."""
        return Counter(p.class_name for p in self.pois)

    def md5(self) -> dict[str, str]:
        """MD5 of the POI GeoJSON and the route graph, as 2.1 startup records carry them."""
        import hashlib

        return {
            "geojson_md5": (
                EMPTY_MD5
                if self.files.pois is None
                else hashlib.md5(self.files.pois.read_bytes()).hexdigest()
            ),
            "route_graph_md5": hashlib.md5(self.files.graph.read_bytes()).hexdigest(),
        }


def _first(directory: Path, patterns: tuple[str, ...], exclude: Path | None = None) -> Path | None:
    return next((p for pat in patterns for p in sorted(directory.glob(pat)) if p != exclude), None)


def env_files(directory: Path) -> EnvFiles:
    """Locate route graph, POI file, policy and site description inside a map directory."""
    if not directory.is_dir():
        raise EnvError(
            f"{directory}: not a directory "
            "(an environment is route_graph.geojson + POIs + policy.yaml)"
        )
    pois = _first(directory, POI_GLOB)
    graph = _first(directory, GRAPH_GLOB, exclude=pois)
    if graph is None:
        raise EnvError(f"{directory}: no route graph file (looked for {', '.join(GRAPH_GLOB)})")
    policy, site = directory / POLICY_NAME, directory / SITE_NAME
    return EnvFiles(
        graph=graph,
        pois=pois,
        policy=policy if policy.is_file() else None,
        site=site if site.is_file() else None,
    )


def metadata_pois(nodes: dict[int, Node]) -> list[Poi]:
    """One static POI per class a node's Nav2 metadata names, so Steps 5-6 can resolve it."""
    return [
        Poi(
            obj_id=f"{cls}_node{nid}".replace(" ", "_"),
            class_name=cls,
            nearest_node_id=nid,
            visual_signature_type="none",
            category=METADATA_CATEGORY,
            x=node.x,
            y=node.y,
            source=METADATA_SOURCE,
        )
        for nid, node in sorted((nid, n) for nid, n in nodes.items() if n.classes)
        for cls in node.classes
    ]


def _bare_note(directory: Path | None, files: EnvFiles, from_metadata: int) -> list[str]:
    missing = [
        what
        for what, path in (("no POI file", files.pois), (f"no {POLICY_NAME}", files.policy))
        if path is None
    ]
    if not missing:
        return []
    uses = []
    if files.pois is None:
        uses.append(f"{from_metadata} POIs from node metadata" if from_metadata else "no POIs")
    if files.policy is None:
        uses.append("the default policy")
    return [f"{directory}: {' and '.join(missing)}: using {' and '.join(uses)}"]


def load_env(directory: Path | None = None) -> Environment:
    """Load a map directory (only the route graph is required); `None` is the bundled FIIR map."""
    files = env_files(directory) if directory is not None else default_env_files()
    (nodes, edges, notes, pois), content_key = load_map(files.graph, files.pois)
    taken = {p.obj_id for p in pois}
    from_metadata = [p for p in metadata_pois(nodes) if p.obj_id not in taken]
    pois += from_metadata
    return Environment(
        files,
        nodes,
        edges if isinstance(edges, EdgeRows) else tuple(edges),
        tuple(pois),
        load_policy(files.policy) if files.policy is not None else Policy(),
        load_site(files.site) if files.site is not None else Site(),
        (*_bare_note(directory, files, len(from_metadata)), *notes),
        content_key,
    )


def default_env_files() -> EnvFiles:
    """The FIIR corridor shipped as package data."""
    root = BUNDLED
    return EnvFiles(
        root / "route_graph.geojson",
        root / "semantic_objects_static.geojson",
        root / POLICY_NAME,
        root / SITE_NAME,
    )


@cache
def default_env() -> Environment:
    """The FIIR corridor, loaded once per process."""
    return load_env(None)
