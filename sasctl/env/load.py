"""Load and check a route graph, a POI file and a policy; every defect names file and field."""

from __future__ import annotations

import gc
import math
from collections import Counter
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from functools import cache
from itertools import repeat
from operator import attrgetter
from pathlib import Path
from typing import TYPE_CHECKING, Any

import orjson

from sasctl.env.model import (
    MAX_COORDINATE_M,
    MAX_NODE_ID,
    Edge,
    EdgeRows,
    Node,
    Perception,
    Poi,
    PoiRows,
    Policy,
    Promotion,
    SemanticTunables,
    Site,
    euclidean,
    tunable_problems,
)
from sasctl.errors import EnvError, located
from sasctl.fileio import InputRefused, read_capped

if TYPE_CHECKING:
    from sasctl.env import typed

# Map and policy files are small (the FIIR map is 20 kB); a larger file is not one of them, and
# reading it whole (a FIFO, /dev/zero) would never end.
MAX_MAP_BYTES = 64 << 20
MAX_POLICY_BYTES = 1 << 20
MAX_YAML_DEPTH = 32


# The exact types orjson gives a JSON number (a bool is a bool, and NaN/Infinity are not JSON).
_NUMBER = (int, float)


# Past this many new containers, a pause ends by moving them out of the collector's view.
FREEZE_FROM = 200_000


@contextmanager
def gc_paused() -> Iterator[None]:
    """No cyclic garbage collection while a big document is parsed and indexed.

    Building a 100,000-node map allocates millions of containers, and every allocation burst
    triggers a collection that walks all of them again: about 80% of orjson's parse time of a
    60 MB graph. Nothing built here is garbage; collection resumes afterwards. When the pause
    built a fleet map's worth, `gc.freeze()` sets what exists aside first: the first collection
    after it would otherwise walk every one of them (0.1-0.2 s), and then again at each full
    collection. Frozen objects are still freed when their last reference goes; only a cycle
    among them would outlive the process's need for it.
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            if gc.get_count()[0] >= FREEZE_FROM:
                gc.freeze()
            gc.enable()


def read_input(path: Path, limit: int) -> bytes:
    """A map or policy file's bytes (regular file, at most `limit`), or an EnvError naming it."""
    try:
        return read_capped(path, limit)
    except FileNotFoundError:
        raise EnvError(located(path, "no such file")) from None
    except OSError as exc:
        raise EnvError(located(path, f"cannot read ({exc.strerror})")) from None
    except InputRefused as exc:
        raise EnvError(located(path, f"{exc.reason}; not a map or policy file")) from None


def _parse_json(path: Path, data: bytes) -> Any:
    try:
        return orjson.loads(data)
    except orjson.JSONDecodeError as exc:
        raise EnvError(located(path, f"not valid JSON ({exc})")) from None


# From this size on, a map file is first decoded by `typed` (msgspec, checked while parsed);
# below it the checker alone is faster than importing msgspec (the bundled map is 20 kB).
TYPED_FROM_BYTES = 1 << 20


def _features(path: Path, doc: Any) -> list[dict[str, Any]]:
    if not isinstance(doc, dict) or not isinstance(doc.get("features"), list):
        raise EnvError(located(path, "not a GeoJSON FeatureCollection", field="features"))
    feats: list[dict[str, Any]] = doc["features"]
    for i, f in enumerate(feats):
        if not isinstance(f, dict):
            raise EnvError(located(path, "a feature must be an object", field=f"features[{i}]"))
    return feats


def _object(path: Path, where: str, value: Any) -> dict[str, Any]:
    """A JSON object field (missing or null is empty); a list or a string is an error."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise EnvError(located(path, f"must be an object, not {type(value).__name__}", field=where))
    return value


def _text(path: Path, where: str, value: Any, default: str) -> str:
    if value is None:
        return default
    if not isinstance(value, str):
        raise EnvError(located(path, f"{_show(value)} is not a string", field=where))
    return value


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:39] + "…"


def _finite(value: Any) -> bool:
    """A real number: not a bool, not NaN or infinite (an int of 400 digits is finite, but
    math.isfinite() cannot convert it: the range checks that follow refuse it)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    return isinstance(value, int) or math.isfinite(value)


def _number(path: Path, where: str, value: Any, limit: float = MAX_COORDINATE_M) -> float:
    if not _finite(value) or abs(value) > limit:
        raise EnvError(
            located(path, f"{_show(value)} is not a finite number within ±{limit:g}", field=where)
        )
    return float(value)


def _int(path: Path, where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_NODE_ID:
        raise EnvError(
            located(path, f"{_show(value)} is not an integer id in 0..{MAX_NODE_ID}", field=where)
        )
    return value


def _point(path: Path, where: str, feature: dict[str, Any]) -> tuple[float, float]:
    geometry = _object(path, f"{where}.geometry", feature.get("geometry"))
    coords = geometry.get("coordinates")
    if not isinstance(coords, list) or len(coords) < 2:
        raise EnvError(located(path, "Point geometry needs [x, y]", field=f"{where}.coordinates"))
    return _number(path, f"{where}.coordinates[0]", coords[0]), _number(
        path, f"{where}.coordinates[1]", coords[1]
    )


def _xy(path: Path, i: int, feature: dict[str, Any], geometry: Any) -> tuple[float, float]:
    """A Point feature's [x, y]: tested inline, or by `_point`, which names what is wrong."""
    coords = geometry.get("coordinates") if type(geometry) is dict else None
    if (
        type(coords) is list
        and len(coords) >= 2
        and type(x := coords[0]) in _NUMBER
        and type(y := coords[1]) in _NUMBER
        and -MAX_COORDINATE_M <= x <= MAX_COORDINATE_M
        and -MAX_COORDINATE_M <= y <= MAX_COORDINATE_M
    ):
        return float(x), float(y)
    return _point(path, f"features[{i}]", feature)


def _check_polyline(path: Path, where: str, geometry: dict[str, Any]) -> None:
    """An edge's drawn polyline is not used for lengths (Nav2's cost is unitless and lengths
    come from the nodes), but a malformed one is a defect of the file: name it."""
    lines = geometry.get("coordinates")
    if lines is None:
        return
    if not isinstance(lines, list):
        raise EnvError(
            located(path, "must be a list of [x, y] points", field=f"{where}.coordinates")
        )
    if geometry.get("type") == "LineString":
        lines = [lines]
    for li, line in enumerate(lines):
        if not isinstance(line, list):
            raise EnvError(
                located(path, "must be a list of [x, y] points", field=f"{where}.coordinates[{li}]")
            )
        for pi, pt in enumerate(line):
            # Nav2's own files nest one level deeper than GeoJSON in places: only a flat
            # [x, y] point is checked, as the route server reads it.
            if isinstance(pt, list) and len(pt) >= 2 and not any(isinstance(v, list) for v in pt):
                at = f"{where}.coordinates[{li}][{pi}]"
                _number(path, f"{at}[0]", pt[0])
                _number(path, f"{at}[1]", pt[1])


# Where Nav2 graphs put a node's semantic class in `metadata`: the SemanticScorer's default key
# `class`, and the Route Server sample's `region: {properties: {class_type: ...}}`.
CLASS_KEYS = ("class", "class_type")


def _strings(value: Any) -> list[str]:
    if isinstance(value, str):
        return [value.strip()] if value.strip() else []
    if isinstance(value, list):
        return [v.strip() for v in value if isinstance(v, str) and v.strip()]
    return []


def node_labels(props: dict[str, Any]) -> tuple[str | None, tuple[str, ...]]:
    """A node's name and semantic classes from its properties and Nav2 `metadata`."""
    meta = props.get("metadata")
    meta = meta if isinstance(meta, dict) else {}
    name = next((n for v in (props.get("name"), meta.get("name")) for n in _strings(v)[:1]), None)
    scopes: list[dict[str, Any]] = [meta]
    region = meta.get("region")
    if isinstance(region, dict):
        scopes.append(region)
        if isinstance(region.get("properties"), dict):
            scopes.append(region["properties"])
    classes: list[str] = []
    for scope in scopes:
        for key in CLASS_KEYS:
            for c in _strings(scope.get(key)):
                if c not in classes:
                    classes.append(c)
    return name, tuple(classes)


def load_graph(path: Path) -> tuple[dict[int, Node], Sequence[Edge], list[str]]:
    """Nav2 Route Server GeoJSON: Point features are nodes, (Multi)LineString features edges.

    Accepts what Nav2's GeoJSON loader accepts: edge ids need not be unique (turtlebot4's graph
    repeats six) and may equal node ids, since Nav2 keys edges by their end nodes. A repeated
    edge id is reported in the returned notes. `cost` is kept, but an edge's length is the
    distance between its end nodes: Nav2's cost is a unitless score that edge scorers may
    override, and Nav2 never reads edge geometry (warehouse_graph's disagrees with its nodes).

    Every value is first tested inline by its exact type and range (what orjson returns for
    a well-formed file); only a value that fails goes to the checker that names the field, so
    a 100,000-node map costs a few type tests per feature, and every error message is the
    checker's.
    """
    with gc_paused():
        return _load_graph(path, read_input(path, MAX_MAP_BYTES))


def _load_graph(path: Path, data: bytes) -> tuple[dict[int, Node], Sequence[Edge], list[str]]:
    if len(data) >= TYPED_FROM_BYTES:
        from sasctl.env import typed

        feats = typed.graph_features(data)
        built = None if feats is None else typed_graph(path, feats)
        if built is not None:
            return built
    return checked_graph(path, data)


def typed_graph(
    path: Path, feats: typed.GraphFeatures
) -> tuple[dict[int, Node], Sequence[Edge], list[str]] | None:
    """`checked_graph`'s result from decoded features, or None where it would look closer (a
    repeated node id, an edge to a missing node, no nodes) and so must read the file itself.

    Column by column (map, zip and set operations run in C): per-feature Python code was most
    of a fleet map's load once parsing no longer was.
    """
    from sasctl.env import typed

    points, lines = typed.split(feats)
    if not points:
        return None
    props = list(map(_PROPERTIES, points))
    ids: list[int] = list(map(_ID, props))
    names: Sequence[Any] = list(map(_NAME, props))
    metas = list(map(_METADATA, props))
    xs, ys = zip(*map(_COORDINATES, points), strict=True)
    if set(map(type, names)) == {str} and set(map(type, metas)) == {type(None)}:
        names = tuple(map(str.strip, names))
        if not all(names):  # a blank name: the node is named "node_<id>"
            names = tuple(n or f"node_{i}" for i, n in zip(ids, names, strict=True))
        fields: Iterator[tuple[Any, ...]] = zip(ids, names, xs, ys, repeat(()))
    else:
        fields = map(_node_fields, ids, names, metas, xs, ys)
    nodes = dict(zip(ids, map(tuple.__new__, repeat(Node), fields), strict=True))
    if len(nodes) != len(ids):
        return None
    eprops = list(map(_PROPERTIES, lines))
    starts: list[int] = list(map(_STARTID, eprops))
    ends: list[int] = list(map(_ENDID, eprops))
    if not (all(map(nodes.__contains__, starts)) and all(map(nodes.__contains__, ends))):
        return None
    eids: list[int] = list(map(_ID, eprops))
    repeated = {}
    if len(set(eids)) != len(eids):
        repeated = {e: n for e, n in Counter(eids).items() if n > 1}
    edges = EdgeRows(nodes, eids, starts, ends, lambda: map(_COST, lines))
    return nodes, edges, _repeat_notes(path, repeated)


_PROPERTIES, _COORDINATES = attrgetter("properties"), attrgetter("geometry.coordinates")
_ID, _NAME, _METADATA = attrgetter("id"), attrgetter("name"), attrgetter("metadata")
_STARTID, _ENDID = attrgetter("startid"), attrgetter("endid")
_COST = attrgetter("properties.cost")


def _node_fields(
    nid: int, name: Any, metadata: Any, x: float, y: float
) -> tuple[int, str, float, float, tuple[str, ...]]:
    """A node's fields as `checked_graph` derives them (name and classes from metadata)."""
    if type(metadata) is dict or type(name) is not str or not name.strip():
        name, classes = node_labels({"name": name, "metadata": metadata})
    else:
        name, classes = name.strip(), ()
    return nid, name or f"node_{nid}", x, y, classes


def checked_graph(path: Path, data: bytes) -> tuple[dict[int, Node], list[Edge], list[str]]:
    """The graph from parsed JSON, every value checked; a defect is an error naming its field."""
    feats = _features(path, _parse_json(path, data))
    nodes: dict[int, Node] = {}
    raw_edges: list[tuple[int, dict[str, Any]]] = []
    lim = MAX_COORDINATE_M
    for i, f in enumerate(feats):
        props = f.get("properties")
        if type(props) is not dict:
            props = _object(path, f"features[{i}].properties", props)
        geometry = f.get("geometry")
        if type(geometry) is not dict:
            geometry = _object(path, f"features[{i}].geometry", geometry)
        gtype = geometry.get("type")
        if gtype == "Point":
            nid = props.get("id")
            if type(nid) is not int or not 0 <= nid <= MAX_NODE_ID:
                nid = _int(path, f"features[{i}].properties.id", nid)
            if nid in nodes:
                raise EnvError(
                    located(path, f"duplicate node id {nid}", field=f"features[{i}].properties.id")
                )
            x, y = _xy(path, i, f, geometry)
            name = props.get("name")
            if type(props.get("metadata")) is dict or type(name) is not str or not name.strip():
                name, classes = node_labels(props)
            else:
                name, classes = name.strip(), ()
            nodes[nid] = Node(nid, name or f"node_{nid}", x, y, classes)
        elif gtype in ("MultiLineString", "LineString"):
            if not _plain_polyline(geometry, gtype, lim):
                _check_polyline(path, f"features[{i}]", geometry)
            raw_edges.append((i, props))
    edges: list[Edge] = []
    seen: set[int] = set()
    repeated: dict[int, int] = {}
    for i, props in raw_edges:
        eid = props.get("id")
        if type(eid) is not int or not 0 <= eid <= MAX_NODE_ID:
            eid = _int(path, f"features[{i}].properties.id", eid)
        if eid in seen:
            repeated[eid] = repeated.get(eid, 1) + 1
        else:
            seen.add(eid)
        start, end = props.get("startid"), props.get("endid")
        a = nodes.get(start) if type(start) is int else None
        b = nodes.get(end) if type(end) is int else None
        if a is None or b is None:
            a = _end(path, f"features[{i}]", props, "startid", eid, nodes)
            b = _end(path, f"features[{i}]", props, "endid", eid, nodes)
        cost = props.get("cost", 0)
        if type(cost) in _NUMBER and 0 <= cost <= 1e9:
            cost_f = float(cost)
        else:
            cost_f = _cost(path, f"features[{i}]", eid, cost)
        edges.append(Edge(eid, a.id, b.id, cost_f, euclidean(a.x, a.y, b.x, b.y)))
    if not nodes:
        raise EnvError(located(path, "the route graph has no Point features (nodes)"))
    return nodes, edges, _repeat_notes(path, repeated)


def _repeat_notes(path: Path, repeated: dict[int, int]) -> list[str]:
    """The note naming edge ids that occur more than once (with their counts), if any."""
    if not repeated:
        return []
    ids = ", ".join(f"{e} ({n}x)" for e, n in sorted(repeated.items()))
    return [
        located(
            path,
            f"{len(repeated)} edge id(s) repeat: {ids}; kept every edge, as Nav2 does",
            field="properties.id",
        )
    ]


def _plain_polyline(geometry: dict[str, Any], gtype: str, lim: float) -> bool:
    """True when every point of the polyline is a flat [x, y] of numbers within ±lim: what
    `_check_polyline` would accept without looking further (anything else goes to it)."""
    lines = geometry.get("coordinates")
    if type(lines) is not list:
        return lines is None
    for line in (lines,) if gtype == "LineString" else lines:
        if type(line) is not list:
            return False
        for pt in line:
            if type(pt) is not list or len(pt) != 2:
                return False
            x, y = pt
            if not (
                type(x) in _NUMBER and type(y) in _NUMBER and -lim <= x <= lim and -lim <= y <= lim
            ):
                return False
    return True


def _end(
    path: Path, where: str, props: dict[str, Any], key: str, eid: int, nodes: dict[int, Node]
) -> Node:
    """An edge's start or end node, or the error naming the field."""
    nid = _int(path, f"{where}.properties.{key}", props.get(key))
    if nid not in nodes:
        raise EnvError(
            located(
                path, f"edge {eid} refers to missing node {nid}", field=f"{where}.properties.{key}"
            )
        )
    return nodes[nid]


def _cost(path: Path, where: str, eid: int, cost: Any) -> float:
    """An edge's cost (null is 0), or the error naming the field."""
    cost_f = 0.0 if cost is None else _number(path, f"{where}.properties.cost", cost, 1e9)
    if cost_f < 0:
        raise EnvError(
            located(
                path, f"edge {eid} has negative cost {cost_f}", field=f"{where}.properties.cost"
            )
        )
    return cost_f


# A fleet map's parsed graph and POIs are kept in the cache (`sasctl.cache`) under the sha256
# of both files and of the code that builds them (these modules).
CACHED_FROM_BYTES = TYPED_FROM_BYTES
CACHE_KIND = "maps"
_BUILDERS = ("load.py", "typed.py", "model.py")

Loaded = tuple[dict[int, Node], Sequence[Edge], list[str], Sequence[Poi]]


def load_map(graph: Path, pois: Path | None) -> tuple[Loaded, str | None]:
    """`load_graph` and `load_pois` (none without a file), and the content key a big map is
    cached under (None for a small one: it loads faster than a cache entry would).

    A cached map is the same objects as a fresh load: the loaders' results for the same bytes.
    """
    graph_data = read_input(graph, MAX_MAP_BYTES)
    poi_data = b"" if pois is None else read_input(pois, MAX_MAP_BYTES)
    digest = None
    if len(graph_data) + len(poi_data) >= CACHED_FROM_BYTES:
        from sasctl import cache

        if cache.enabled():
            here = Path(__file__).parent
            # The paths too: the loader's notes name the files as given (`located`), and a
            # copy of the map elsewhere must not warn about the first one's path.
            named = str(graph).encode() + b"\0" + (b"" if pois is None else str(pois).encode())
            parts = (named, graph_data, b"" if pois is None else b"pois:" + poi_data)
            digest = cache.key(parts, tuple(str(here / m) for m in _BUILDERS))
            if digest is not None:
                with gc_paused():  # the map's objects, rebuilt from the entry's columns
                    hit = _from_columns(cache.load(CACHE_KIND, digest))
                if hit is not None:
                    return hit, digest
    with gc_paused():
        nodes, edges, notes = _load_graph(graph, graph_data)
        del graph_data  # 60 MB of a fleet map: not held while the POIs are read
        found = [] if pois is None else _load_pois(pois, poi_data, nodes)
    loaded: Loaded = (nodes, edges, notes, found)
    if digest is not None:
        from sasctl import cache

        cache.store(CACHE_KIND, digest, _to_columns(loaded))
    return loaded, digest


# A cache entry holds columns of str, int, float and tuples (pickled and read back in C), not
# `Node`s and `Poi`s: pickling each object by its methods took longer than parsing the map.
_NODE_COLUMNS = attrgetter("id", "name", "x", "y", "classes")
_POI_COLUMNS = attrgetter(*Poi.__dataclass_fields__)  # in Poi's field order
_COLUMNS_FORMAT = 1


def _to_columns(loaded: Loaded) -> tuple[Any, ...]:
    nodes, edges, notes, pois = loaded
    if isinstance(edges, EdgeRows):
        edge_cols = edges.columns()
    else:  # the checker's edges (a big map only it could read)
        edge_cols = ([e.id for e in edges], [e.start for e in edges], [e.end for e in edges],
                     [e.cost for e in edges])  # fmt: skip
    node_cols = tuple(zip(*map(_NODE_COLUMNS, nodes.values()), strict=True))
    if isinstance(pois, PoiRows):
        poi_cols = pois.columns()
    else:  # the checker's POIs
        poi_cols = tuple(zip(*map(_POI_COLUMNS, pois), strict=True))
    return (_COLUMNS_FORMAT, node_cols, edge_cols, notes, poi_cols)


def _from_columns(entry: Any) -> Loaded | None:
    """The loaded map from a cache entry, or None when it is not one (rebuilt then)."""
    try:
        fmt, node_cols, edge_cols, notes, poi_cols = entry
        if fmt != _COLUMNS_FORMAT or type(notes) is not list:
            return None
        ids = node_cols[0]
        nodes = dict(
            zip(ids, map(tuple.__new__, repeat(Node), zip(*node_cols, strict=True)), strict=True)
        )
        edges = EdgeRows.of(nodes, edge_cols)
        pois: Sequence[Poi] = PoiRows(poi_cols) if poi_cols else []
    except (TypeError, ValueError, IndexError):
        return None
    return nodes, edges, notes, pois


def load_pois(path: Path, nodes: dict[int, Node]) -> Sequence[Poi]:
    """Static POI GeoJSON; every POI must name an existing nearest node.

    As in `load_graph`, values are tested inline and only a failing one goes to the checker.
    """
    with gc_paused():
        return _load_pois(path, read_input(path, MAX_MAP_BYTES), nodes)


def _load_pois(path: Path, data: bytes, nodes: dict[int, Node]) -> Sequence[Poi]:
    if len(data) >= TYPED_FROM_BYTES:
        from sasctl.env import typed

        feats = typed.poi_features(data)
        built = None if feats is None else typed_pois(feats, nodes)
        if built is not None:
            return built
    return checked_pois(path, data, nodes)


def typed_pois(feats: typed.PoiFeatures, nodes: dict[int, Node]) -> Sequence[Poi] | None:
    """`checked_pois`'s result from decoded features, or None where it would look closer (an
    empty or repeated obj_id, a nearest node that is not one) and so must read the file.

    Column by column, as `typed_graph`."""
    if not feats:
        return []
    obj_ids, nearest, attrs, coords, *texts = zip(*map(_POI_FIELDS, feats), strict=True)
    if not all(obj_ids) or len(set(obj_ids)) != len(obj_ids):
        return None
    if not set(nearest).issubset(nodes):
        return None
    xs, ys = zip(*coords, strict=True)
    cls, sig, cat, src = (
        tuple(default if v is None else v for v in column) if None in column else column
        for column, (_, default) in zip(texts, POI_TEXTS, strict=True)
    )
    attrs = tuple({} if a is None else a for a in attrs)
    return PoiRows((obj_ids, cls, nearest, sig, cat, xs, ys, attrs, src))


def checked_pois(path: Path, data: bytes, nodes: dict[int, Node]) -> list[Poi]:
    """The POIs from parsed JSON, every value checked; a defect is an error naming its field."""
    feats = _features(path, _parse_json(path, data))
    pois: list[Poi] = []
    seen: set[str] = set()
    for i, f in enumerate(feats):
        props = f.get("properties")
        if type(props) is not dict:
            props = _object(path, f"features[{i}].properties", props)
        obj_id = props.get("obj_id")
        if not isinstance(obj_id, str) or not obj_id:
            raise EnvError(
                located(path, "missing obj_id", field=f"features[{i}].properties.obj_id")
            )
        if obj_id in seen:
            raise EnvError(
                located(
                    path, f"duplicate obj_id {obj_id!r}", field=f"features[{i}].properties.obj_id"
                )
            )
        seen.add(obj_id)
        nn = props.get("nearest_node_id")
        if type(nn) is not int or nn not in nodes:
            nn = _nearest_node(path, f"features[{i}].properties", obj_id, nn, nodes)
        x, y = _xy(path, i, f, f.get("geometry"))
        attrs = props.get("attributes")
        if type(attrs) is not dict:
            attrs = _object(path, f"features[{i}].properties.attributes", attrs)
        texts = [
            v
            if type(v := props.get(key)) is str
            else _text(path, f"features[{i}].properties.{key}", v, default)
            for key, default in POI_TEXTS
        ]
        pois.append(Poi(obj_id, texts[0], nn, texts[1], texts[2], x, y, dict(attrs), texts[3]))
    return pois


# The POI's text properties with their defaults, in the order they are checked (and Poi's).
POI_TEXTS = (
    ("class_name", ""),
    ("visual_signature_type", "none"),
    ("category", ""),
    ("source", "manual"),
)
_POI_FIELDS = attrgetter(
    "properties.obj_id",
    "properties.nearest_node_id",
    "properties.attributes",
    "geometry.coordinates",
    *(f"properties.{key}" for key, _ in POI_TEXTS),
)


def _nearest_node(path: Path, where: str, obj_id: str, value: Any, nodes: dict[int, Node]) -> int:
    """A POI's nearest_node_id, or the error naming the field."""
    nn = _int(path, f"{where}.nearest_node_id", value)
    if nn not in nodes:
        raise EnvError(
            located(
                path,
                f"POI {obj_id!r} names nearest_node_id {nn}, which is not a node",
                field=f"{where}.nearest_node_id",
            )
        )
    return nn


# Upper bounds of the policy's numbers (beyond them the value is a typo, not a policy): speeds
# in m/s and rad/s, distances in metres, counts.
POLICY_LIMITS = {
    "linear_max_ms": 10.0,
    "angular_max_rads": 10.0,
    "max_goal_distance_m": MAX_COORDINATE_M,
    "pose_confirmation_radius_m": 1000.0,
    "min_frequency": 1e6,
    "min_l3b": 1e6,
}  # (m3_jaccard_threshold and min_consistency: tunable_problems says "must be in (0, 1]")


@cache
def _strict_loader() -> Any:
    """The YAML loader class, built on first use: yaml is imported only when a YAML file is
    read (the bundled map's policy comes from its JSON twin), not at every start-up."""
    import yaml

    class StrictLoader(yaml.SafeLoader):
        """SafeLoader without aliases (a 376-byte "billion laughs" expands to gigabytes) and with
        bounded nesting (50,000 `[` exhaust the composer's recursion): a policy needs neither."""

        _depth = 0

        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()  # type: ignore[no-untyped-call]
                raise yaml.composer.ComposerError(
                    None, None, "aliases (*name) are not allowed in a policy", event.start_mark
                )
            self._depth += 1
            try:
                if self._depth > MAX_YAML_DEPTH:
                    raise yaml.composer.ComposerError(
                        None,
                        None,
                        f"nested deeper than {MAX_YAML_DEPTH} levels",
                        self.peek_event().start_mark,  # type: ignore[no-untyped-call]
                    )
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1

    return StrictLoader


def load_yaml(path: Path, data: bytes) -> Any:
    """Parse YAML without aliases and with bounded depth; errors name the file on one line."""
    import yaml

    try:
        text = data.decode("utf-8")
        return yaml.load(text, Loader=_strict_loader())
    except UnicodeDecodeError as exc:
        raise EnvError(located(path, f"not UTF-8 ({exc.reason} at byte {exc.start})")) from None
    except yaml.YAMLError as exc:
        raise EnvError(
            located(path, "not valid YAML (" + " ".join(str(exc).split()) + ")")
        ) from None
    except RecursionError:
        raise EnvError(located(path, f"nested deeper than {MAX_YAML_DEPTH} levels")) from None


# The bundled map's YAML files ship with a JSON twin holding the same document (tests check
# they parse equal), read instead: the default `sasctl resolve` then never imports yaml.
BUNDLED = Path(__file__).resolve().parent / "data" / "fiir"


def json_twin(path: Path) -> Path | None:
    """The JSON twin of a bundled YAML file, if it has one."""
    twin = path.with_suffix(".json")
    return twin if path.parent == BUNDLED and twin.is_file() else None


def _read_yaml(path: Path) -> Any:
    """A YAML file's document ({} when empty): capped read, no aliases, bounded depth."""
    twin = json_twin(path)
    if twin is not None:
        return orjson.loads(twin.read_bytes())
    doc = load_yaml(path, read_input(path, MAX_POLICY_BYTES))
    return {} if doc is None else doc


class _Section:
    """One mapping of policy.yaml, read key by key; an error names `section.key`.

    A plain class, not a dataclass: this module is imported on every start-up, and creating
    a dataclass (compiling its generated methods, ~0.7 ms) costs more than reading a policy."""

    __slots__ = ("data", "path", "where")

    def __init__(self, path: Path, where: str, data: dict[str, Any]) -> None:
        self.path = path
        self.where = where  # the dotted name of this mapping ("" at the top level)
        self.data = data

    def field(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def section(self, key: str) -> _Section:
        v = self.data.get(key) or {}
        if not isinstance(v, dict):
            raise EnvError(located(self.path, "must be a mapping", field=self.field(key)))
        return _Section(self.path, self.field(key), v)

    def num(self, key: str, default: float) -> float:
        v = self.data.get(key, default)
        limit = POLICY_LIMITS.get(key, MAX_COORDINATE_M)
        if not _finite(v) or not 0 <= v <= limit:
            raise EnvError(
                located(self.path, f"{_show(v)} is not a number in [0, {limit:g}]",
                        field=self.field(key))
            )  # fmt: skip
        return float(v)

    def flag(self, key: str, default: bool) -> bool:
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            raise EnvError(located(self.path, f"{v!r} is not true/false", field=self.field(key)))
        return v

    def strs(self, key: str, default: tuple[str, ...]) -> tuple[str, ...]:
        v = self.data.get(key, list(default))
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            raise EnvError(located(self.path, "must be a list of strings", field=self.field(key)))
        return tuple(v)

    def problem(self, key: str, message: str) -> EnvError:
        return EnvError(located(self.path, message, field=self.field(key)))


def _perception(sec: _Section) -> Perception:
    """`tunables.perception`: the v4.8 detection filter's three numbers."""
    base = Perception()
    admit = sec.num("admit_observations", base.admit_observations)
    if admit < 1 or admit != int(admit):
        raise sec.problem("admit_observations", f"{admit:g} must be a whole number of at least 1")
    return Perception(
        static_precedence=sec.flag("static_precedence", base.static_precedence),
        merge_radius_m=sec.num("merge_radius_m", base.merge_radius_m),
        admit_observations=int(admit),
    )


def _semantic(sec: _Section) -> SemanticTunables:
    """`tunables.semantic`: whether the L3a semantic step runs, and its bar (two cosines)."""
    base = SemanticTunables()
    semantic = SemanticTunables(
        enabled=sec.flag("enabled", base.enabled),
        threshold=sec.num("threshold", base.threshold),
        margin=sec.num("margin", base.margin),
    )
    for key in ("threshold", "margin"):
        if getattr(semantic, key) > 1.0:
            raise sec.problem(key, f"{getattr(semantic, key)} must be in [0, 1] (a cosine)")
    return semantic


def load_policy(path: Path) -> Policy:
    """policy.yaml; unknown keys are ignored, a wrong type is an error naming the key."""
    doc = _read_yaml(path)
    if not isinstance(doc, dict):
        raise EnvError(located(path, "policy must be a mapping"))
    base = Policy()
    top = _Section(path, "", doc)
    vel, safety, tun = (
        top.section("velocity_bounds"),
        top.section("safety"),
        top.section("tunables"),
    )
    promo = tun.section("promotion")
    policy = Policy(
        allowed_actions=top.strs("allowed_actions", base.allowed_actions),
        allowed_node_types=top.strs("allowed_node_types", base.allowed_node_types),
        linear_max_ms=vel.num("linear_max_ms", base.linear_max_ms),
        angular_max_rads=vel.num("angular_max_rads", base.angular_max_rads),
        require_node_exists=safety.flag("require_node_exists", True),
        require_action_in_allowlist=safety.flag("require_action_in_allowlist", True),
        block_navigation_during_spin=safety.flag("block_navigation_during_spin", True),
        max_goal_distance_m=safety.num("max_goal_distance_m", base.max_goal_distance_m),
        pose_confirmation_radius_m=tun.num(
            "pose_confirmation_radius_m", base.pose_confirmation_radius_m
        ),
        m3_jaccard_threshold=tun.num("m3_jaccard_threshold", base.m3_jaccard_threshold),
        promotion=Promotion(
            min_frequency=int(promo.num("min_frequency", base.promotion.min_frequency)),
            min_consistency=promo.num("min_consistency", base.promotion.min_consistency),
            min_l3b=int(promo.num("min_l3b", base.promotion.min_l3b)),
        ),
        perception=_perception(tun.section("perception")),
        semantic=_semantic(tun.section("semantic")),
    )
    for name, problem in tunable_problems(policy.promotion, policy.m3_jaccard_threshold):
        key = name if name == "m3_jaccard_threshold" else f"promotion.{name}"
        raise tun.problem(key, problem)
    return policy


SITE_KEYS = ("robot", "description", "segments")


def load_site(path: Path) -> Site:
    """site.yaml: how the prompts name the robot and describe the site; every key optional."""
    doc = _read_yaml(path)
    if not isinstance(doc, dict):
        raise EnvError(located(path, "site must be a mapping of robot, description, segments"))
    base = Site()
    values: dict[str, str] = {}
    for key in SITE_KEYS:
        v = doc.get(key, getattr(base, key))
        if not isinstance(v, str) or not v.strip() or "\n" in v.strip():
            raise EnvError(located(path, f"{v!r} is not a one-line text", field=key))
        values[key] = v.strip()
    return Site(**values)
