"""Load and check a route graph, a POI file and a policy; every defect names file and field."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import orjson
import yaml

from sasctl.env.model import (
    MAX_COORDINATE_M,
    MAX_NODE_ID,
    Edge,
    Node,
    Perception,
    Poi,
    Policy,
    Promotion,
    SemanticTunables,
    Site,
    euclidean,
    tunable_problems,
)
from sasctl.errors import EnvError, located
from sasctl.fileio import InputRefused, read_capped

# Map and policy files are small (the FIIR map is 20 kB); a larger file is not one of them, and
# reading it whole (a FIFO, /dev/zero) would never end.
MAX_MAP_BYTES = 64 << 20
MAX_POLICY_BYTES = 1 << 20
MAX_YAML_DEPTH = 32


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


def _read_json(path: Path) -> Any:
    try:
        return orjson.loads(read_input(path, MAX_MAP_BYTES))
    except orjson.JSONDecodeError as exc:
        raise EnvError(located(path, f"not valid JSON ({exc})")) from None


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


def load_graph(path: Path) -> tuple[dict[int, Node], list[Edge], list[str]]:
    """Nav2 Route Server GeoJSON: Point features are nodes, (Multi)LineString features edges.

    Accepts what Nav2's GeoJSON loader accepts: edge ids need not be unique (turtlebot4's graph
    repeats six) and may equal node ids, since Nav2 keys edges by their end nodes. A repeated
    edge id is reported in the returned notes. `cost` is kept, but an edge's length is the
    distance between its end nodes: Nav2's cost is a unitless score that edge scorers may
    override, and Nav2 never reads edge geometry (warehouse_graph's disagrees with its nodes).
    """
    feats = _features(path, _read_json(path))
    nodes: dict[int, Node] = {}
    raw_edges: list[tuple[str, dict[str, Any]]] = []
    for i, f in enumerate(feats):
        where = f"features[{i}]"
        props = _object(path, f"{where}.properties", f.get("properties"))
        geometry = _object(path, f"{where}.geometry", f.get("geometry"))
        gtype = geometry.get("type")
        if gtype == "Point":
            nid = _int(path, f"{where}.properties.id", props.get("id"))
            if nid in nodes:
                raise EnvError(
                    located(path, f"duplicate node id {nid}", field=f"{where}.properties.id")
                )
            x, y = _point(path, where, f)
            name, classes = node_labels(props)
            nodes[nid] = Node(nid, name or f"node_{nid}", x, y, classes)
        elif gtype in ("MultiLineString", "LineString"):
            _check_polyline(path, where, geometry)
            raw_edges.append((where, props))
    edges: list[Edge] = []
    first_use: dict[int, str] = {}
    repeated: dict[int, int] = {}
    for where, props in raw_edges:
        eid = _int(path, f"{where}.properties.id", props.get("id"))
        if eid in first_use:
            repeated[eid] = repeated.get(eid, 1) + 1
        else:
            first_use[eid] = where
        ends = []
        for key in ("startid", "endid"):
            nid = _int(path, f"{where}.properties.{key}", props.get(key))
            if nid not in nodes:
                raise EnvError(
                    located(
                        path,
                        f"edge {eid} refers to missing node {nid}",
                        field=f"{where}.properties.{key}",
                    )
                )
            ends.append(nid)
        cost = props.get("cost", 0)
        cost_f = 0.0 if cost is None else _number(path, f"{where}.properties.cost", cost, 1e9)
        if cost_f < 0:
            raise EnvError(
                located(
                    path, f"edge {eid} has negative cost {cost_f}", field=f"{where}.properties.cost"
                )
            )
        a, b = nodes[ends[0]], nodes[ends[1]]
        edges.append(Edge(eid, ends[0], ends[1], cost_f, euclidean(a.x, a.y, b.x, b.y)))
    if not nodes:
        raise EnvError(located(path, "the route graph has no Point features (nodes)"))
    notes: list[str] = []
    if repeated:
        ids = ", ".join(f"{e} ({n}x)" for e, n in sorted(repeated.items()))
        notes.append(
            located(
                path,
                f"{len(repeated)} edge id(s) repeat: {ids}; kept every edge, as Nav2 does",
                field="properties.id",
            )
        )
    return nodes, edges, notes


def load_pois(path: Path, nodes: dict[int, Node]) -> list[Poi]:
    """Static POI GeoJSON; every POI must name an existing nearest node."""
    feats = _features(path, _read_json(path))
    pois: list[Poi] = []
    seen: set[str] = set()
    for i, f in enumerate(feats):
        where = f"features[{i}].properties"
        props = _object(path, where, f.get("properties"))
        obj_id = props.get("obj_id")
        if not isinstance(obj_id, str) or not obj_id:
            raise EnvError(located(path, "missing obj_id", field=f"{where}.obj_id"))
        if obj_id in seen:
            raise EnvError(located(path, f"duplicate obj_id {obj_id!r}", field=f"{where}.obj_id"))
        seen.add(obj_id)
        nn = _int(path, f"{where}.nearest_node_id", props.get("nearest_node_id"))
        if nn not in nodes:
            raise EnvError(
                located(
                    path,
                    f"POI {obj_id!r} names nearest_node_id {nn}, which is not a node",
                    field=f"{where}.nearest_node_id",
                )
            )
        x, y = _point(path, f"features[{i}]", f)
        attrs = _object(path, f"{where}.attributes", props.get("attributes"))

        def text(key: str, default: str, props: dict[str, Any] = props, at: str = where) -> str:
            return _text(path, f"{at}.{key}", props.get(key), default)

        pois.append(
            Poi(
                obj_id=obj_id,
                class_name=text("class_name", ""),
                nearest_node_id=nn,
                visual_signature_type=text("visual_signature_type", "none"),
                category=text("category", ""),
                x=x,
                y=y,
                attributes=dict(attrs),
                source=text("source", "manual"),
            )
        )
    return pois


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


class _StrictLoader(yaml.SafeLoader):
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


def load_yaml(path: Path, data: bytes) -> Any:
    """Parse YAML without aliases and with bounded depth; errors name the file on one line."""
    try:
        text = data.decode("utf-8")
        return yaml.load(text, Loader=_StrictLoader)
    except UnicodeDecodeError as exc:
        raise EnvError(located(path, f"not UTF-8 ({exc.reason} at byte {exc.start})")) from None
    except yaml.YAMLError as exc:
        raise EnvError(
            located(path, "not valid YAML (" + " ".join(str(exc).split()) + ")")
        ) from None
    except RecursionError:
        raise EnvError(located(path, f"nested deeper than {MAX_YAML_DEPTH} levels")) from None


def _read_yaml(path: Path) -> Any:
    """A YAML file's document ({} when empty): capped read, no aliases, bounded depth."""
    doc = load_yaml(path, read_input(path, MAX_POLICY_BYTES))
    return {} if doc is None else doc


@dataclass(frozen=True)
class _Section:
    """One mapping of policy.yaml, read key by key; an error names `section.key`."""

    path: Path
    where: str  # the dotted name of this mapping ("" at the top level)
    data: dict[str, Any]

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
