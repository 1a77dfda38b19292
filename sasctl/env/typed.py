"""A fleet map's GeoJSON decoded straight into typed structs (msgspec), checked while parsed.

The checker in `load.py` parses a file into dicts and lists with orjson and then tests every
value in Python: on a 100,000-node graph (60 MB) the parse alone builds some ten million
objects. Here msgspec decodes each feature into a struct of only the fields the loader reads,
testing types and ranges as it parses (an id in 0..MAX_NODE_ID, a coordinate within
±MAX_COORDINATE_M, a cost in [0, 1e9]; a bool is never a number) and skipping the rest.

The schema accepts a strict subset of what the checker accepts, so a file it takes gives the
checker's result exactly. Anything else returns None and the checker reads the file itself,
naming what is wrong: a defect, or a shape only the lenient reader takes (3-D points, other
geometry types, Nav2's deeper-nested polylines, null properties). `load.py` calls this only
for big files: msgspec's import (~25 ms) would cost more than it saves on a small map.
"""

from __future__ import annotations

from itertools import compress, repeat
from operator import attrgetter, is_, is_not
from typing import Annotated, Any

import msgspec
from msgspec import Meta, Struct

from sasctl.env.model import MAX_COORDINATE_M, MAX_NODE_ID

_Coord = Annotated[float, Meta(ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M)]
_Id = Annotated[int, Meta(ge=0, le=MAX_NODE_ID)]
_Cost = Annotated[float, Meta(ge=0, le=1e9)]
_Xy = tuple[_Coord, _Coord]


# gc=False: these structs hold only numbers, strings and (for metadata, attributes) parsed JSON,
# which cannot refer back to them, so they never take part in a reference cycle.
class _Point(Struct, tag_field="type", tag="Point", gc=False):
    coordinates: _Xy


class _Line(Struct, tag_field="type", tag="LineString", gc=False):
    coordinates: list[_Xy] | None = None


class _MultiLine(Struct, tag_field="type", tag="MultiLineString", gc=False):
    coordinates: list[list[_Xy]] | None = None


class _GraphProps(Struct, gc=False):
    id: _Id
    name: Any = None
    metadata: Any = None
    startid: _Id | None = None
    endid: _Id | None = None
    cost: _Cost | None = 0.0


class _GraphFeature(Struct, gc=False):
    geometry: _Point | _Line | _MultiLine
    properties: _GraphProps


class _Graph(Struct, gc=False):
    features: list[_GraphFeature]


class _Location(Struct, gc=False):
    coordinates: _Xy  # a POI's geometry type is not read: only its [x, y]


class _PoiProps(Struct, gc=False):
    obj_id: str
    nearest_node_id: int
    attributes: dict[str, Any] | None = None
    class_name: str | None = None
    visual_signature_type: str | None = None
    category: str | None = None
    source: str | None = None


class _PoiFeature(Struct, gc=False):
    geometry: _Location
    properties: _PoiProps


class _Pois(Struct, gc=False):
    features: list[_PoiFeature]


_GRAPH = msgspec.json.Decoder(_Graph)
_POIS = msgspec.json.Decoder(_Pois)

GraphFeatures = list[_GraphFeature]
PoiFeatures = list[_PoiFeature]


def graph_features(data: bytes) -> GraphFeatures | None:
    """The graph's features, every value in range, or None for the checker to read."""
    try:
        return _GRAPH.decode(data).features
    except (msgspec.DecodeError, RecursionError):
        return None


def poi_features(data: bytes) -> PoiFeatures | None:
    """The POI file's features, every value typed, or None for the checker to read."""
    try:
        return _POIS.decode(data).features
    except (msgspec.DecodeError, RecursionError):
        return None


def split(feats: GraphFeatures) -> tuple[GraphFeatures, GraphFeatures]:
    """The nodes (Point features) and the edges, each in file order."""
    kinds = list(map(type, map(_GEOMETRY, feats)))  # map and compress iterate in C
    n = kinds.count(_Point)
    if kinds[:n].count(_Point) == n:  # nodes first, as Nav2's files and most others have them
        return feats[:n], feats[n:]
    points = list(compress(feats, map(is_, kinds, repeat(_Point))))
    return points, list(compress(feats, map(is_not, kinds, repeat(_Point))))


_GEOMETRY = attrgetter("geometry")
