""" "Any plant except the ones on the south wall", "not the south-wall plants, ...", "orice
plantă, dar nu cele de lângă geamul de sud": a negation that excludes the instances of a class
in an area, said by a compass word. The area is read as `placement` reads it (the words of each
instance's own description), so what is excluded is known, not guessed; what the negation
leaves is then resolved among the class's other instances."""

from __future__ import annotations

from collections.abc import Sequence

from sasctl.env import Poi
from sasctl.resolve.semantic.placement import asked, place, where_words
from sasctl.text import normalize


def excluded_by_area(
    pois: Sequence[Poi], words: Sequence[str], classes: frozenset[str]
) -> frozenset[int]:
    """The nodes of the one class's instances the negated `words` place by a compass area (no
    rank: "the middle one" names one instance, which the cascade reads by name), when some
    instance of the class is left outside it; else nothing."""
    area, rank = asked(words)
    if not area or rank is not None or len(classes) != 1:
        return frozenset()
    (cls,) = classes
    mine = [p for p in pois if p.class_name == cls]
    # One compass word is an area ("the south wall"); two are a corner ("the north-east
    # corner"), which a description says with its rank words ("North area, easternmost").
    where = _area_words if len(area) == 1 else where_words
    got = place(words, [where(p) for p in mine], [""] * len(mine), plural=True)
    if got is None or not got.chosen:
        return frozenset()
    gone = [mine[k] for k in got.chosen]
    kept = [p for k, p in enumerate(mine) if k not in got.chosen]
    if not kept or any(_between(p, gone) for p in kept):
        return frozenset()  # an instance amid the excluded ones: the words did not mean an area
    return frozenset(p.nearest_node_id for p in gone)


def _between(poi: Poi, group: Sequence[Poi]) -> bool:
    """Whether `poi` lies within the box the `group` spans (on a wall: between two of them)."""
    xs, ys = [p.x for p in group], [p.y for p in group]
    return min(xs) <= poi.x <= max(xs) and min(ys) <= poi.y <= max(ys)


def _area_words(poi: Poi) -> frozenset[str]:
    """The words of the area a POI's description opens with ("South wall", "North area"), and
    its `side`: only these say where a group of instances is. A rank or a cluster later in it
    ("easternmost plant", "westernmost of east cluster") places one instance, not an area, so
    "except the ones on the east side" excludes no plant (there is no east wall) and escalates."""
    text = poi.attributes.get("location_description")
    head = text.split(",")[0] if isinstance(text, str) else ""
    side = poi.attributes.get("side")
    return frozenset(normalize(f"{head} {side if isinstance(side, str) else ''}").split())
