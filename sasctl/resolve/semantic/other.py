""" "Not the men's room, the other one", "nu la baia bărbaților, la cealaltă": what a negation
leaves points only at the other instance of what it negated. Said alone, "the other one" asks
for nothing the model can read; with the negated instance's class it is that class's instance
the negation did not exclude, when exactly one is left (`other_node`)."""

from __future__ import annotations

from collections.abc import Sequence

from sasctl.env import Environment
from sasctl.resolve.semantic.affordances import naming
from sasctl.resolve.semantic.words import OTHER

# Words that may stand beside "other" in such a rest without asking for anything of their own.
_BESIDE = frozenset("one ones the a an la pe to at please pls then instead cel cea".split())


def only_other(words: Sequence[str]) -> bool:
    """Whether `words` (normalised) say only "the other one"."""
    said = set(words)
    return bool(said & OTHER) and said <= OTHER | _BESIDE


def other_class(env: Environment, avoid: frozenset[int]) -> str | None:
    """The one class every POI at the `avoid` nodes belongs to, when it has an instance at
    another node; else None (the rest points at nothing known, and escalates)."""
    kinds = {p.class_name for p in env.pois if p.nearest_node_id in avoid}
    if len(kinds) != 1:
        return None
    (kind,) = kinds
    left = {p.nearest_node_id for p in env.pois if p.class_name == kind} - avoid
    return kind if left else None


def other_node(env: Environment, avoid: frozenset[int], said: Sequence[str]) -> int | None:
    """The one node "the other one" points at once `avoid` is excluded: the other part of the
    one room excluded and named in the negated words `said` ("not the main entrance of CB203,
    the other one": its exit side; "not the entrance" names no room), else
    the one instance of the excluded class left. None when that is not exactly one node ("not
    CB204, the other one": two labs are left, and which is a guess)."""
    rooms = {
        naming(p.attributes["room_number"])
        for p in env.pois
        if p.nearest_node_id in avoid and "room_number" in p.attributes
    }
    if len(rooms) == 1 and rooms <= set(said):
        (room,) = rooms
        parts = {
            p.nearest_node_id
            for p in env.pois
            if "room_number" in p.attributes and naming(p.attributes["room_number"]) == room
        } - avoid
        if parts:
            return next(iter(parts)) if len(parts) == 1 else None
    kind = other_class(env, avoid)
    if kind is None:
        return None
    left = {p.nearest_node_id for p in env.pois if p.class_name == kind} - avoid
    return next(iter(left)) if len(left) == 1 else None
