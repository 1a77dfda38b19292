"""Where a landmark points: "near X", "next to X" as geometry over the map's POIs.

A class answer placed by a landmark must be the instance of its class clearly nearest to it;
otherwise "next to" does not tell the instances apart and the cascade escalates.
"""

from __future__ import annotations

from collections.abc import Sequence

from sasctl.env import Environment, Poi, euclidean
from sasctl.resolve.semantic.placement import where_words

# "The lab next to the toilet": the nearest instance to the landmark must be this much nearer
# than the next one, or "next to" does not tell them apart.
LANDMARK_CLEAR_M = 1.0
LANDMARK_RATIO = 2.5  # or this many times as far (objects a few dozen cm from the landmark)


def near_landmark(
    env: Environment, answer: int, landmark: int, named: frozenset[str] = frozenset()
) -> bool:
    """Whether `answer` is where "near `landmark`" points: for a class of a POI at it, the
    instance clearly nearest to the landmark (`nearest_clear`). A class's only instance is
    trivially its nearest, so it is near only at the landmark's node or when its description
    has a word of `named` (the landmark's words: the extinguisher is "next to CB202 door",
    not near CB204's)."""
    pois = env.pois
    for cls in {p.class_name for p in pois if p.nearest_node_id == answer}:
        same = [p for p in pois if p.class_name == cls]
        if nearest_clear(anchor(env, landmark, cls), same) != answer:
            continue
        if len(same) > 1 or answer == landmark or not named.isdisjoint(where_words(same[0])):
            return True
    return False


def anchor(env: Environment, landmark: int, cls: str) -> tuple[float, float]:
    """Where a landmark is: its POIs of other classes than `cls` (the window at plant_5's
    node, not the plant), else its node."""
    there = [p for p in env.pois if p.nearest_node_id == landmark and p.class_name != cls]
    if not there:
        at = env.nodes[landmark]
        return at.x, at.y
    return sum(p.x for p in there) / len(there), sum(p.y for p in there) / len(there)


def nearest_clear(at: tuple[float, float], pois: Sequence[Poi]) -> int | None:
    """The node of the POI nearest to `at` when no other is nearly as near: the next one
    `LANDMARK_CLEAR_M` farther, or `LANDMARK_RATIO` times as far; else None."""
    dist = sorted((euclidean(at[0], at[1], p.x, p.y), p.nearest_node_id) for p in pois)
    if not dist:
        return None
    (d1, n1) = dist[0]
    rest = [d for d, n in dist[1:] if n != n1]
    if rest and rest[0] - d1 < LANDMARK_CLEAR_M and rest[0] < LANDMARK_RATIO * d1:
        return None
    return n1
