"""Domain values of the robot's world: nodes, edges, POIs, the safety policy."""

from __future__ import annotations

import math
import operator
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from itertools import repeat
from typing import Any, NamedTuple, overload

from sasctl.errors import UsageError

# Route-graph ids are non-negative (-1 is the log's "negation refused" marker) and must survive
# the audit log's 64-bit integers and ComputeRoute's messages: anything else is not a node id.
MAX_NODE_ID = 2**31 - 1
# Map coordinates are metres in a building's frame; beyond this a number is a corrupt file.
MAX_COORDINATE_M = 1e6


class BadPose(UsageError):
    """A pose that is not X,Y[,YAW] in finite numbers; the CLI prefixes the option name."""


@dataclass(frozen=True, slots=True)
class Pose:
    """Robot pose in the map frame (metres, radians)."""

    x: float
    y: float
    yaw: float = 0.0

    def as_list(self) -> list[float]:
        """[x, y, yaw] as the logs' start_pose / end_pose."""
        return [self.x, self.y, self.yaw]

    @classmethod
    def parse(cls, text: str) -> Pose:
        """`X,Y` or `X,Y,YAW` (metres, radians); anything else raises BadPose."""
        try:
            values = [float(v.strip()) for v in text.split(",")]
        except ValueError:
            values = []
        if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
            raise BadPose(f"{text!r}: expected X,Y or X,Y,YAW in metres and radians")
        return cls(*values)


class Node(NamedTuple):
    """A route-graph node (Nav2 Route Server Point feature); `classes` from its `metadata`.

    A named tuple, not a dataclass like the other domain values: a fleet map builds 100,000
    nodes and 250,000 edges, and a tuple is built in a third of a frozen dataclass's time.
    """

    id: int
    name: str
    x: float
    y: float
    classes: tuple[str, ...] = ()


class Edge(NamedTuple):
    """A directed route-graph edge: `cost` is Nav2's unitless score, `length` node to node, m."""

    id: int
    start: int
    end: int
    cost: float
    length: float


class EdgeRows(Sequence[Edge]):
    """A graph's edges as columns, made `Edge` tuples on first use.

    Resolving never reads an edge; only paths, counts and the contract's checks do. A fleet
    map's 250,000 `Edge` tuples (with their lengths) are built when one is first asked for,
    from columns the loader has already checked (every end a node, every cost in range).
    """

    __slots__ = ("_columns", "_edges", "_nodes")

    def __init__(
        self,
        nodes: Mapping[int, Node],
        ids: Sequence[int],
        starts: Sequence[int],
        ends: Sequence[int],
        costs: Callable[[], Iterable[float | None]],  # None: null in the file, cost 0
    ) -> None:
        self._nodes = nodes
        self._columns = (ids, starts, ends, costs)
        self._edges: tuple[Edge, ...] | None = None

    def _all(self) -> tuple[Edge, ...]:
        if self._edges is None:
            nodes, hypot = self._nodes, math.hypot
            ids, starts, ends, costs = self._columns
            out = []
            for eid, s, e, cost in zip(ids, starts, ends, costs(), strict=True):
                a, b = nodes[s], nodes[e]
                # = euclidean(a.x, a.y, b.x, b.y), inlined
                out.append(Edge(eid, s, e, 0.0 if cost is None else cost,
                                hypot(a.x - b.x, a.y - b.y)))  # fmt: skip
            self._edges = tuple(out)
        return self._edges

    def __len__(self) -> int:
        return len(self._columns[0])

    def columns(self) -> tuple[Sequence[int], Sequence[int], Sequence[int], list[float | None]]:
        """Ids, start and end nodes, costs (None: null, cost 0): what the map cache keeps."""
        ids, starts, ends, costs = self._columns
        return ids, starts, ends, list(costs())

    @classmethod
    def of(
        cls,
        nodes: Mapping[int, Node],
        columns: tuple[Sequence[int], Sequence[int], Sequence[int], list[float | None]],
    ) -> EdgeRows:
        """The edges from `columns()`."""
        ids, starts, ends, costs = columns
        return cls(nodes, ids, starts, ends, partial(iter, costs))

    @overload
    def __getitem__(self, index: int) -> Edge: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[Edge, ...]: ...
    def __getitem__(self, index: int | slice) -> Edge | tuple[Edge, ...]:
        return self._all()[index]

    def __iter__(self) -> Iterator[Edge]:
        return iter(self._all())


@dataclass(frozen=True, slots=True)
class Poi:
    """A static point of interest with its confirmation signature and attributes."""

    obj_id: str
    class_name: str
    nearest_node_id: int
    visual_signature_type: str
    category: str
    x: float
    y: float
    attributes: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)
    source: str = "manual"

    @property
    def seating(self) -> bool:
        """True for a designated seating / resting spot (§4.3, block 5)."""
        a = self.attributes
        return a.get("seating") is True or str(a.get("use", "")).lower() == "resting spot"


# Each field's slot setter, in Poi's field order: `poi_rows` fills the slots in C.
_POI_SLOTS = tuple(getattr(Poi, f).__set__ for f in Poi.__dataclass_fields__)


def poi_rows(columns: Sequence[Sequence[Any]]) -> list[Poi]:
    """`[Poi(*row) for row in zip(*columns)]` (columns in field order), filled column by column.

    A fleet map builds 30,000 POIs, and the frozen dataclass's `__init__` (a Python call per
    POI, an `object.__setattr__` per field) was half of reading them; the slots are set here by
    their descriptors, from C loops. Poi has no `__post_init__` for this to skip (a test builds
    both ways and compares every field).
    """
    out: list[Poi] = list(map(object.__new__, repeat(Poi, len(columns[0]))))
    for put, column in zip(_POI_SLOTS, columns, strict=True):
        deque(map(put, out, column), maxlen=0)
    return out


class PoiRows(Sequence[Poi]):
    """A fleet map's POIs as columns (in Poi's field order), each `Poi` built on first use.

    Indexing the labels reads the columns; resolving reads the one POI it answers with. A
    POI read by index is built alone; iterating builds the rest (the ones already built are
    kept, so a POI is one object however it was reached). Equal to any sequence of the same
    POIs, as the tuple it stands for.
    """

    __slots__ = ("_all", "_columns", "_one")

    def __init__(self, columns: Sequence[Sequence[Any]]) -> None:
        if len(columns) != len(_POI_SLOTS) or len({len(c) for c in columns}) > 1:
            raise ValueError("POI columns: one per field, all of one length")
        self._columns = tuple(columns)
        self._one: dict[int, Poi] = {}
        self._all: tuple[Poi, ...] | None = None

    def column(self, name: str) -> Sequence[Any]:
        """One field of every POI (`obj_id`, `class_name`, ..., in order)."""
        return self._columns[_POI_FIELD_INDEX[name]]

    def columns(self) -> tuple[Sequence[Any], ...]:
        """Every field's column, in Poi's field order (what the map cache keeps)."""
        return self._columns

    def _built(self) -> tuple[Poi, ...]:
        if self._all is None:
            out = poi_rows(self._columns)
            for i, poi in tuple(self._one.items()):  # a snapshot: another thread may add one
                out[i] = poi
            self._all = tuple(out)
        return self._all

    def __len__(self) -> int:
        return len(self._columns[0])

    @overload
    def __getitem__(self, index: int) -> Poi: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[Poi, ...]: ...
    def __getitem__(self, index: int | slice) -> Poi | tuple[Poi, ...]:
        if self._all is not None or isinstance(index, slice):
            return self._built()[index]
        poi = self._one.get(index)
        if poi is not None:
            return poi
        i = range(len(self._columns[0]))[index]  # IndexError; a negative index made positive
        poi = self._one.get(i)
        if poi is None:
            poi = self._one[i] = Poi(*[c[i] for c in self._columns])
        return poi

    def __iter__(self) -> Iterator[Poi]:
        return iter(self._built())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, PoiRows | tuple | list):
            return len(self) == len(other) and all(map(operator.eq, self, other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]  # as a list's: equal to sequences, not hashable

    def __repr__(self) -> str:
        return f"PoiRows({len(self)} POIs)"

    def __reduce__(self) -> tuple[type[PoiRows], tuple[tuple[Sequence[Any], ...]]]:
        return PoiRows, (self._columns,)


_POI_FIELD_INDEX = {f: i for i, f in enumerate(Poi.__dataclass_fields__)}


@dataclass(frozen=True, slots=True)
class Promotion:
    """The M3 promotion criteria of §5.2."""

    min_frequency: int = 3
    min_consistency: float = 0.80
    min_l3b: int = 1

    def admits(self, frequency: int, consistency: float, l3b: int) -> bool:
        """All three criteria met: given often enough, consistently enough, by the VLM."""
        return (
            frequency >= self.min_frequency
            and consistency >= self.min_consistency
            and l3b >= self.min_l3b
        )


@dataclass(frozen=True, slots=True)
class Perception:
    """The v4.8 detection filter's tunables (§4.2 Step 5, §7.1; `sasctl.perception`)."""

    static_precedence: bool = True  # a static POI of a class outranks detections of that class
    merge_radius_m: float = 1.5  # detections of one class this close are one object
    admit_observations: int = 3  # sightings before a detection enters the manifest


@dataclass(frozen=True, slots=True)
class SemanticTunables:
    """policy.yaml `tunables.semantic`: the L3a semantic step (after Steps 0-6) and its bar."""

    # Off by default: the paper's Algorithm 1 is the cascade unless a policy (or `--cascade
    # semantic`) opts in; the step's measured precision is below the 98% target.
    enabled: bool = False
    threshold: float = 0.55  # cosine the best target must reach (chosen on the dev half)
    margin: float = 0.1  # over the best target sharing none of its nodes (dev half)


@dataclass(frozen=True, slots=True)
class Policy:
    """policy.yaml (executive-contract safety policy) plus the tunables the paper fixes."""

    allowed_actions: tuple[str, ...] = (
        "ComputeRoute",
        "FollowPath",
        "NavigateToPose",
        "Spin",
        "Stop",
    )
    allowed_node_types: tuple[str, ...] = ("POI", "junction")
    linear_max_ms: float = 0.5
    angular_max_rads: float = 1.0
    require_node_exists: bool = True
    require_action_in_allowlist: bool = True
    block_navigation_during_spin: bool = True
    max_goal_distance_m: float = 50.0
    pose_confirmation_radius_m: float = 1.5
    m3_jaccard_threshold: float = 0.6
    promotion: Promotion = Promotion()
    perception: Perception = Perception()
    semantic: SemanticTunables = SemanticTunables()


@dataclass(frozen=True, slots=True)
class Site:
    """Who the robot is and where it drives, as the L3b prompts describe them (`site.yaml`)."""

    robot: str = "the robot"
    description: str = "an autonomous mobile robot navigating a building along a route graph"
    segments: str = "route segments"  # what an edge is called: "corridor segments" on FIIR

    @property
    def header(self) -> str:
        """The first line of the L3b decision prompt."""
        return f"You are the navigation brain of {self.robot}, {self.description}."


def tunable_problems(promotion: Promotion, threshold: float | None = None) -> list[tuple[str, str]]:
    """(field, problem) for each tunable outside its meaningful range; empty when all are fine.

    The ranges keep the paper's guarantees: a Jaccard threshold or a consistency of 0 would
    accept anything, and `min_l3b` below 1 would promote instructions the VLM never reasoned
    about (deterministic ones, which §5.2 condition 3 exists to keep out).
    """
    out: list[tuple[str, str]] = []
    if threshold is not None and not 0.0 < threshold <= 1.0:
        out.append(("m3_jaccard_threshold", f"{threshold} must be in (0, 1]"))
    if promotion.min_frequency < 1:
        out.append(("min_frequency", f"{promotion.min_frequency} must be at least 1"))
    if not 0.0 < promotion.min_consistency <= 1.0:
        out.append(("min_consistency", f"{promotion.min_consistency} must be in (0, 1]"))
    if promotion.min_l3b < 1:
        out.append(("min_l3b", f"{promotion.min_l3b} must be at least 1"))
    return out


def euclidean(ax: float, ay: float, bx: float, by: float) -> float:
    """Straight-line distance in metres."""
    return math.hypot(ax - bx, ay - by)
