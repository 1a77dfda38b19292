"""What the semantic step can answer (`Target`: a class, an attribute, a POI, a digest example,
`not_here`) and what it decided (`Verdict`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sasctl.digest.load import PromotionEntry
from sasctl.env import Environment
from sasctl.resolve.semantic.affordances import Vocabulary, attribute_true, poi_documents


@dataclass(frozen=True, slots=True)
class Target:
    """Something the step can answer: a group of nodes and the phrases that describe it."""

    key: str  # "class:restroom", "attr:seating", "poi:lab_cb204", "example:3", "not_here"
    nodes: frozenset[int]
    pois: tuple[int, ...]  # indices into env.pois (empty for examples and not_here)
    phrases: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Verdict:
    """What the step decided: a node (with how) or an escalation reason, and what it saw."""

    node_id: int | None
    reason: str
    info: dict[str, Any]  # the record's extra.semantic_match


def targets(
    env: Environment, vocab: Vocabulary, promotions: Sequence[tuple[int, PromotionEntry]]
) -> list[Target]:
    """Every target of one map + vocabulary + digest, in a stable order."""
    out: list[Target] = []
    by_class: dict[str, list[int]] = {}
    for i, p in enumerate(env.pois):
        by_class.setdefault(p.class_name, []).append(i)
    for cls, idx in sorted(by_class.items()):
        phrases = (cls.replace("_", " "), *vocab.classes.get(cls, ()))
        nodes = frozenset(env.pois[i].nearest_node_id for i in idx)
        out.append(Target(f"class:{cls}", nodes, tuple(idx), tuple(dict.fromkeys(phrases))))
    for key, phrases in sorted(vocab.attributes.items()):
        idx = [i for i, p in enumerate(env.pois) if attribute_true(p, key)]
        if idx and phrases:
            nodes = frozenset(env.pois[i].nearest_node_id for i in idx)
            out.append(Target(f"attr:{key}", nodes, tuple(idx), phrases))
    for i, p in enumerate(env.pois):
        out.append(Target(f"poi:{p.obj_id}", frozenset({p.nearest_node_id}), (i,),
                          poi_documents(p)))  # fmt: skip
    for pref, entry in promotions:
        for text in entry.examples:
            out.append(Target(f"example:{pref}", frozenset({entry.node_id}), (), (text,)))
    if vocab.not_here:
        out.append(Target("not_here", frozenset(), (), vocab.not_here))
    return out
