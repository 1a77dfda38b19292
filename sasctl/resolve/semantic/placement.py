"""Which instances of a class an instruction places by where they are, in the words of the map's
own descriptions: "the plants on the south wall" (plant_1..3: "South wall, ..."), "the middle
one of the three plants on the south wall" (plant_2: "middle plant"), "the plant in the
north-east corner" (plant_4: "North area, easternmost plant").

Steps 2-4 read "south" as the south window's `side` and answer the window; the guards then see
another class than the one asked and escalate. The surveyed descriptions already say where
each instance is, so:

1. the *area*: the compass words of the instruction ("south", "north-east", "sudic" through
   its gloss) keep the instances whose description has a word starting with each
   ("easternmost" is in the east);
2. the *rank*: an ordinal or superlative ("middle", "westernmost", "furthest east") keeps the
   one instance of that area whose description has that word;
3. the answer: one instance; or, for a plural ("the plants on the south wall") or one room
   (CB203's two doors at the "eastern end"), every instance left is acceptable and the
   nearest to the robot is chosen. A rank that picks no single instance (none, or several,
   described so: "the easternmost plant" of plant_1 and plant_4) places none, and the step
   escalates rather than let the model choose; two instances of an area left for a singular
   are not placed.

Pure functions over words; `SemanticStep.placed` supplies the descriptions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sasctl.env import Poi
from sasctl.resolve.semantic.affordances import PLACEHOLDERS
from sasctl.resolve.semantic.words import COMPASS
from sasctl.text import normalize

# Ranks a description states outright.
RANKS = frozenset(
    "middle central easternmost westernmost northernmost southernmost".split()
)  # fmt: skip
# "furthest east", "farthest west", "most northern": the superlative a description uses.
_FAR = frozenset("furthest farthest most".split())


@dataclass(frozen=True, slots=True)
class Placed:
    """Instances (indices of the candidates given) an instruction places, and how; none
    chosen: its words rank them, but do not pick one."""

    chosen: tuple[int, ...]
    area: tuple[str, ...]
    rank: str | None


def _root(word: str) -> str | None:
    for root, others in COMPASS.items():
        if word in others or word == root or word in (f"{root}ern", f"{root}erly"):
            return root
    return None


def asked(words: Sequence[str]) -> tuple[tuple[str, ...], str | None]:
    """(the compass areas, the rank) an instruction gives."""
    area: list[str] = []
    rank: str | None = None
    for k, w in enumerate(words):
        if w in RANKS:
            rank = w
            continue
        root = _root(w)
        if root is None:
            continue
        if k > 0 and words[k - 1] in _FAR:
            rank = f"{root}ernmost"
        elif root not in area:
            area.append(root)
    return tuple(area), rank


def place(
    words: Sequence[str],
    descriptions: Sequence[frozenset[str]],
    rooms: Sequence[str],
    plural: bool,
) -> Placed | None:
    """The candidates (by their description words and room numbers, "" for none) the
    instruction places, or None."""
    area, rank = asked(words)
    if not area and rank is None:
        return None
    keep = [
        k for k, d in enumerate(descriptions) if all(any(w.startswith(r) for w in d) for r in area)
    ]
    if rank is not None:
        ranked = [k for k in keep if rank in descriptions[k]]
        # Without an area, every instance said to be that way counts ("the plant furthest
        # west": plant_3 is "westernmost of east cluster", plant_5 a "western plant").
        root = next((r for r in COMPASS if rank.startswith(r)), None)
        said = [k for k in keep if root and any(w.startswith(root) for w in descriptions[k])]
        if len(ranked) != 1 or (not area and len(said) > 1):
            return Placed((), area, rank)  # placed, but not as one: which is not clear
        keep = ranked
    if not keep or len(keep) == len(descriptions):
        return None  # nothing, or the whole class: the words do not place one
    one_room = len({rooms[k] for k in keep}) == 1 and rooms[keep[0]] != ""
    if len(keep) > 1 and not (plural or one_room):
        return None
    return Placed(tuple(keep), area, rank)


def where_words(poi: Poi) -> frozenset[str]:
    """The words of a POI's text attributes (its location description, its side)."""
    return frozenset(
        w
        for v in poi.attributes.values()
        if isinstance(v, str) and v.strip().lower() not in PLACEHOLDERS
        for w in normalize(v).split()
    )
