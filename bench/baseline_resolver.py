"""A literal transcription of Algorithm 1 (§4.2): the baseline the compiled resolver is timed
against, and the reference its answers are tested against.

Per call it normalises and tokenises the instruction, every promoted example, every node name,
obj_id, attribute value and class name, and scans all of them, exactly as the pseudo-code reads.
It uses the uncached text functions so no cache flatters it. `prepare` + `resolve_prepared`
is the same cascade with the labels and the examples' tokens prepared once and scanned
linearly: the baseline a competent user would write (bench_resolve times both). It shares with
`sasctl.resolve.resolver` only the definitions of what a label is (which attribute values
count, a class's aliases, the proximity words) and the two near-tie margins, so any difference
in answers is a difference in the cascade itself. It has no negation guard: that is the
compiled resolver's addition, and the tests show what this baseline does without it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sasctl.digest.load import PromotionEntry
from sasctl.env import Environment, Poi, Pose
from sasctl.resolve.labels import PROXIMITY, attribute_labels, class_aliases
from sasctl.resolve.refs import NODE_REF
from sasctl.resolve.resolver import M3_NEAR_TIE, PROXIMITY_NEAR_TIE_M
from sasctl.text import normalize_nocache, tokenize_nocache


@dataclass(frozen=True, slots=True)
class Answer:
    """What Algorithm 1 returns: (node_id, method) or escalate, plus the step and M3 match."""

    node_id: int | None
    method: str
    step: int | None
    match: dict[str, Any] | None = None


ESCALATE = Answer(None, "escalate", None)


def _inside(label: str, padded: str) -> bool:
    return bool(label) and f" {label} " in padded


@dataclass(frozen=True, slots=True)
class Prepared:
    """Every label and promoted example normalised and tokenised: the work Algorithm 1 would
    repeat on every call, done once. Scanning them is still linear in the map and digest."""

    env: Environment
    examples: tuple[tuple[frozenset[str], int, int, str, int, int], ...]  # tokens, idx, k, ...
    names: tuple[tuple[str, int], ...]  # (normalised name, node id)
    obj_ids: tuple[tuple[str, Poi], ...]
    attributes: tuple[tuple[tuple[str, ...], Poi], ...]
    aliases: tuple[tuple[tuple[str, ...], str], ...]  # (class aliases, class name)
    by_class: dict[str, tuple[Poi, ...]]
    proximity: tuple[str, ...]


def prepare(env: Environment, promotions: Sequence[PromotionEntry]) -> Prepared:
    """Normalise and tokenise every label and example once."""
    by_class: dict[str, list[Poi]] = {}
    for o in env.pois:
        by_class.setdefault(o.class_name, []).append(o)
    return Prepared(
        env,
        tuple(
            (tokenize_nocache(normalize_nocache(e)), idx, k, e, p.node_id, p.frequency)
            for idx, p in enumerate(promotions)
            for k, e in enumerate(p.examples)
        ),
        tuple((normalize_nocache(n.name), n.id) for n in env.nodes.values()),
        tuple((normalize_nocache(o.obj_id), o) for o in env.pois),
        tuple((tuple(normalize_nocache(v) for v in attribute_labels(o)), o) for o in env.pois),
        tuple((tuple(class_aliases(c)), c) for c in by_class),
        {c: tuple(v) for c, v in by_class.items()},
        tuple(normalize_nocache(k) for k in PROXIMITY),
    )


def resolve(
    env: Environment,
    promotions: Sequence[PromotionEntry],
    instruction: str,
    pose: Pose | None = None,
    threshold: float = 0.6,
) -> Answer:
    """Algorithm 1, line by line: every label normalised again on every call."""
    return resolve_prepared(prepare(env, promotions), instruction, pose, threshold)


def resolve_prepared(
    prep: Prepared, instruction: str, pose: Pose | None = None, threshold: float = 0.6
) -> Answer:
    """Algorithm 1 over labels prepared once: one linear scan per step."""
    env = prep.env
    text = normalize_nocache(instruction)
    padded = f" {text} "

    # Step 0 - Preference match (M3)
    tokens = tokenize_nocache(text)
    scored = []
    for et, idx, k, e, node, freq in prep.examples:
        union = tokens | et
        j = len(tokens & et) / len(union) if union else 0.0
        if j > 0:
            scored.append((j, idx, k, e, node, freq))
    candidates = [c for c in scored if c[0] >= threshold]
    if candidates and len({c[4] for c in candidates}) == 1:
        best = min(candidates, key=lambda c: (-c[0], c[1], c[2]))
        rivals = [c[0] for c in scored if c[4] != best[4]]
        if not rivals or best[0] - max(rivals) >= M3_NEAR_TIE:
            match = {
                "preference_idx": best[1],
                "jaccard_score": round(best[0], 3),
                "matched_example": best[3],
                "frequency": best[5],
                "threshold": threshold,
            }
            return Answer(best[4], "L3a_m3_preference", 0, match)

    # Step 1 - Explicit node ID
    ids = {int(n) for n in NODE_REF.findall(text)}
    existing = [n for n in ids if n in env.nodes]
    if len(existing) == 1:
        return Answer(existing[0], "L3a_deterministic", 1)

    # Step 2 - Node name match
    matches = []
    for name, nid in prep.names:
        if _inside(name, padded) or (text and padded in f" {name} "):
            matches.append(nid)
    if len(matches) == 1:
        return Answer(matches[0], "L3a_deterministic", 2)

    # Step 3 - Object ID match
    objs = [o for oid, o in prep.obj_ids if _inside(oid, padded)]
    if len(objs) == 1:
        return Answer(objs[0].nearest_node_id, "L3a_deterministic", 3)

    # Step 4 - Attribute scoring
    scores = []
    for values, o in prep.attributes:
        scores.append((sum(1 for v in values if _inside(v, padded)), o))
    top = max((s for s, _ in scores), default=0)
    best_objs = [o for s, o in scores if s == top]
    if top > 0 and len(best_objs) == 1:
        return Answer(best_objs[0].nearest_node_id, "L3a_deterministic", 4)

    # Step 5 - Single-class match
    classes = {c for aliases, c in prep.aliases if any(_inside(a, padded) for a in aliases)}
    if len(classes) == 1:
        (c,) = classes
        of_class = prep.by_class[c]
        if len(of_class) == 1:
            return Answer(of_class[0].nearest_node_id, "L3a_deterministic", 5)

        # Step 6 - Proximity + class
        if any(_inside(k, padded) for k in prep.proximity) and pose is not None:
            ranked = sorted(
                (math.hypot(pose.x - o.x, pose.y - o.y), i) for i, o in enumerate(of_class)
            )
            if ranked[1][0] - ranked[0][0] >= PROXIMITY_NEAR_TIE_M:
                return Answer(of_class[ranked[0][1]].nearest_node_id, "L3a_deterministic", 6)

    return ESCALATE
