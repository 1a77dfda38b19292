"""Rooms told apart by their numbers: "take me to the lab" on a map of three labs says which
lab is meant without saying which, so the nearest one is a guess.

A class whose instances carry different `room_number` values (FIIR's CB202, CB203 and CB204
laboratories) is a set of rooms people name, unlike interchangeable fixtures (two restrooms,
five plants: "the toilet" is whichever is nearest). When the instruction names such a class
with a definite article ("the lab", "the manufacturing lab") and the step would answer with the
nearest instance, the step escalates. A need that names no class ("my lecture starts soon"),
"a lab", "any lab" and "the nearest lab" still answer with the nearest.
"""

from __future__ import annotations

from collections.abc import Sequence

from sasctl.env import Environment
from sasctl.resolve.semantic.words import PROXIMITY_WORDS

ROOM_KEY = "room_number"
_DEFINITE = frozenset({"the", "that", "this"})
# Between the article and the class word: a word that still asks for any of them.
_ANY = PROXIMITY_WORDS | frozenset({"any", "other", "another", "free", "empty", "open"})


def numbered_classes(env: Environment) -> frozenset[str]:
    """Classes whose instances have at least two different room numbers."""
    rooms: dict[str, set[str]] = {}
    for p in env.pois:
        value = p.attributes.get(ROOM_KEY)
        if isinstance(value, str) and value.strip():
            rooms.setdefault(p.class_name, set()).add(value.strip().casefold())
    return frozenset(c for c, numbers in rooms.items() if len(numbers) > 1)


def definite(words: Sequence[str], spans: Sequence[tuple[int, int, tuple[str, ...]]],
             classes: frozenset[str]) -> str | None:  # fmt: skip
    """The class of `classes` the words name as one particular instance ("the lab", "the
    manufacturing lab"), or None."""
    for start, _, named in spans:
        hit = next((c for c in named if c in classes), None)
        if hit is None:
            continue
        before = list(words[max(0, start - 2) : start])
        if before and before[-1] in _DEFINITE:
            return hit
        if len(before) == 2 and before[0] in _DEFINITE and before[1] not in _ANY:
            return hit
    return None
