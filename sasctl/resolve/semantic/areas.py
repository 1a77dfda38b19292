""" "Any plant except the ones on the south wall", "not the south-wall plants, ...", "orice
plantă, dar nu cele de lângă geamul de sud": a negation that excludes the instances of a class
in an area, said by a compass word. The area is read as `placement` reads it (the words of each
instance's own description), so what is excluded is known, not guessed; what the negation
leaves is then resolved among the class's other instances."""

from __future__ import annotations

from collections.abc import Sequence

from sasctl.env import Poi
from sasctl.resolve.semantic.placement import asked, place, where_words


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
    got = place(words, [where_words(p) for p in mine], [""] * len(mine), plural=True)
    if got is None or not got.chosen:
        return frozenset()
    gone = frozenset(mine[k].nearest_node_id for k in got.chosen)
    left = {p.nearest_node_id for p in mine} - gone
    return gone if left else frozenset()
