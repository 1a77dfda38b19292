"""L2's v4.8 detection filter: which live detections may enter the manifest (§4.2 Step 5, §7.1).

The v4.7.4 navigator merged every YOLO detection into the semantic objects, and transient chair
detections flooded the VLM context. The v4.8 fix, with `policy.yaml` tunables
(`tunables.perception`), applies three rules to each observation, in this order:

1. A detection within `merge_radius_m` of a static POI of its class *is* that POI: merged into it.
2. `static_precedence`: a detection of a class that has static POIs is dropped; the surveyed
   instances are the reliable ones, and Steps 5-6 stay stable.
3. Detections of one class within `merge_radius_m` of each other are one object (a *track*):
   a duplicate in the same observation, or a sighting near a track from earlier observations,
   which then moves with it (drift). A track is admitted once seen in `admit_observations`
   observations, and forgotten after as many observations in a row without a sighting (an
   admitted object briefly out of view stays in the manifest, a flicker never gets in).

The navigator feeds one observation per decision cycle. `Filtered.record()` is the decision's
`perception` object: the admitted objects exactly as the manifest and the resolver got them,
and every merged or dropped detection with why. `admitted_from_record` turns that back into
objects, so replaying a v4.8 log needs nothing the log does not carry. An admitted object is a
class, a position, its nearest node and a confidence; other attributes a robot reports are not
carried, since a replay could not have them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from sasctl.contract import STATIC_SOURCES
from sasctl.env import Environment, Perception, Poi, euclidean

FILTER_NAME = "v4.8"
_T = TypeVar("_T", Poi, "_Track")


@dataclass(slots=True, eq=False)  # identity: two tracks may hold equal values
class _Track:
    """One live object across observations: its latest sighting and how often it was seen."""

    obj_id: str
    class_name: str
    x: float
    y: float
    nearest_node_id: int
    source: str
    category: str
    confidence: float | None
    order: int  # creation order, the tie-break that keeps the oldest track
    seen: int = 1
    missed: int = 0

    def sight(self, d: Poi) -> None:
        self.x, self.y, self.nearest_node_id = d.x, d.y, d.nearest_node_id
        self.confidence = _confidence(d)
        self.seen += 1
        self.missed = 0

    def poi(self) -> Poi:
        attrs = {} if self.confidence is None else {"confidence": self.confidence}
        return Poi(
            obj_id=self.obj_id,
            class_name=self.class_name,
            nearest_node_id=self.nearest_node_id,
            visual_signature_type="none",
            category=self.category,
            x=self.x,
            y=self.y,
            attributes=attrs,
            source=self.source,
        )


@dataclass(frozen=True, slots=True)
class Filtered:
    """One observation through the filter: the admitted objects and what became of the rest."""

    observation: int
    admitted: tuple[Poi, ...]
    seen: tuple[int, ...]  # observations behind each admitted object
    merged: tuple[dict[str, Any], ...] = ()
    dropped: tuple[dict[str, Any], ...] = ()

    def record(self) -> dict[str, Any]:
        """The decision record's `perception` object."""
        return {
            "filter": FILTER_NAME,
            "observation": self.observation,
            "admitted": [_admitted(p, n) for p, n in zip(self.admitted, self.seen, strict=True)],
            "merged": list(self.merged),
            "dropped": list(self.dropped),
        }


def settings(p: Perception) -> dict[str, Any]:
    """The filter's tunables as the startup record states them."""
    return {
        "filter": FILTER_NAME,
        "static_precedence": p.static_precedence,
        "merge_radius_m": p.merge_radius_m,
        "admit_observations": p.admit_observations,
    }


@dataclass
class PerceptionFilter:
    """The v4.8 filter over one environment's static POIs; holds the tracks between calls."""

    env: Environment
    tunables: Perception
    observations: int = 0
    _tracks: list[_Track] = field(default_factory=list)
    _created: int = 0

    def __post_init__(self) -> None:
        static: dict[str, list[Poi]] = {}
        for p in self.env.pois:
            if p.source in STATIC_SOURCES:
                static.setdefault(p.class_name, []).append(p)
        self._static = static

    def observe(self, detections: Iterable[Poi]) -> Filtered:
        """Take one observation's detections; return the objects admitted after it."""
        self.observations += 1
        radius = self.tunables.merge_radius_m
        merged: list[dict[str, Any]] = []
        dropped: list[dict[str, Any]] = []
        sighted: set[int] = set()  # ids of tracks seen in this observation
        for d in sorted(detections, key=lambda d: (d.class_name, d.x, d.y, d.obj_id)):
            statics = self._static.get(d.class_name, ())
            poi = _nearest(statics, d.x, d.y, radius)
            if poi is not None:
                merged.append(_detection(d, into=poi.obj_id))
            elif statics and self.tunables.static_precedence:
                dropped.append(_detection(d, reason=f"static_precedence: {d.class_name!r}"))
            else:
                self._associate(d, sighted, merged)
        self._merge_tracks(merged)
        for t in list(self._tracks):
            if id(t) in sighted:
                continue
            t.missed += 1
            if t.missed >= self.tunables.admit_observations:
                self._tracks.remove(t)
                dropped.append(_track_entry(t, f"expired: unseen in {t.missed} observations"))
        need = self.tunables.admit_observations
        admitted = sorted(
            (t for t in self._tracks if t.seen >= need), key=lambda t: (t.class_name, t.obj_id)
        )
        for t in sorted(self._tracks, key=lambda t: (t.class_name, t.obj_id)):
            if t.seen < need and id(t) in sighted:
                dropped.append(_track_entry(t, f"pending: seen in {t.seen} of {need} observations"))
        return Filtered(
            self.observations,
            tuple(t.poi() for t in admitted),
            tuple(t.seen for t in admitted),
            tuple(merged),
            tuple(dropped),
        )

    def _associate(self, d: Poi, sighted: set[int], merged: list[dict[str, Any]]) -> None:
        same = [t for t in self._tracks if t.class_name == d.class_name]
        track = _nearest(same, d.x, d.y, self.tunables.merge_radius_m)
        if track is None:
            self._created += 1
            t = _Track(d.obj_id, d.class_name, d.x, d.y, d.nearest_node_id, d.source,
                       d.category, _confidence(d), self._created)  # fmt: skip
            self._tracks.append(t)
            sighted.add(id(t))
        elif id(track) in sighted:
            merged.append(_detection(d, into=track.obj_id))  # a duplicate in this observation
        else:
            if d.obj_id != track.obj_id:  # the detector renamed it; the track keeps its id
                merged.append(_detection(d, into=track.obj_id))
            track.sight(d)
            sighted.add(id(track))

    def _merge_tracks(self, merged: list[dict[str, Any]]) -> None:
        """Two tracks of one class that drifted within the radius are one object: keep the older."""
        radius = self.tunables.merge_radius_m
        ordered = sorted(self._tracks, key=lambda t: t.order)
        gone: set[int] = set()
        for i, t in enumerate(ordered):
            if id(t) in gone:
                continue
            for u in ordered[i + 1 :]:
                if id(u) in gone or u.class_name != t.class_name:
                    continue
                if euclidean(t.x, t.y, u.x, u.y) <= radius:
                    t.seen = max(t.seen, u.seen)
                    t.missed = min(t.missed, u.missed)
                    gone.add(id(u))
                    merged.append(_track_entry(u, into=t.obj_id))
        if gone:
            self._tracks = [t for t in self._tracks if id(t) not in gone]


def admitted_from_record(entries: Iterable[Mapping[str, Any] | None]) -> tuple[Poi, ...]:
    """The admitted objects of a logged `perception` object (or its frame column), as Pois."""
    out: list[Poi] = []
    for e in entries:
        if e is None:
            continue
        x, y, node = e.get("x"), e.get("y"), e.get("nearest_node_id")
        obj_id, cls = e.get("obj_id"), e.get("class_name")
        if not (isinstance(obj_id, str) and isinstance(cls, str) and isinstance(node, int)):
            continue
        if not (isinstance(x, int | float) and isinstance(y, int | float)):
            continue
        conf = e.get("confidence")
        out.append(
            Poi(
                obj_id=obj_id,
                class_name=cls,
                nearest_node_id=node,
                visual_signature_type="none",
                category=str(e.get("category") or "dynamic"),
                x=float(x),
                y=float(y),
                attributes={} if conf is None else {"confidence": float(conf)},
                source=str(e.get("source") or "yolo"),
            )
        )
    return tuple(out)


def _confidence(d: Poi) -> float | None:
    c = d.attributes.get("confidence")
    return float(c) if isinstance(c, int | float) and not isinstance(c, bool) else None


def _nearest(items: Iterable[_T], x: float, y: float, radius: float) -> _T | None:
    best: tuple[float, str, _T] | None = None
    for it in items:
        dist = euclidean(x, y, it.x, it.y)
        if dist <= radius and (best is None or (dist, it.obj_id) < best[:2]):
            best = (dist, it.obj_id, it)
    return None if best is None else best[2]


def _detection(d: Poi, *, into: str | None = None, reason: str | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"obj_id": d.obj_id, "class_name": d.class_name, "x": d.x, "y": d.y}
    if into is not None:
        out["into"] = into
    if reason is not None:
        out["reason"] = reason
    return out


def _track_entry(
    t: _Track, reason: str | None = None, *, into: str | None = None
) -> dict[str, Any]:
    return _detection(t.poi(), into=into, reason=reason)


def _admitted(p: Poi, seen: int) -> dict[str, Any]:
    return {
        "obj_id": p.obj_id,
        "class_name": p.class_name,
        "category": p.category,
        "source": p.source,
        "x": p.x,
        "y": p.y,
        "nearest_node_id": p.nearest_node_id,
        "confidence": p.attributes.get("confidence"),
        "observations": seen,
    }
