"""The environment's names compiled for Steps 1-6: node names, obj_ids, attribute values, classes.

Every label is normalised once (§4.2) into a word tuple. "Label L appears in instruction I" means
L's words occur contiguously in I's normalised words, which is exactly `f" {L} " in f" {I} "` on
the normalised strings: containment on word boundaries, so "cb20" does not match "cb204".
A `PhraseIndex` answers "which labels occur in these words" in one pass over the words instead of
one substring scan per label.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Generic, TypeVar

from sasctl.env import Environment, Poi
from sasctl.text import normalize

# Step 6 keywords (§4.2 names "closest", "nearest", "cel mai apropiat"); feminine and "aproape"
# forms are the same request in Romanian.
PROXIMITY = (
    "closest",
    "nearest",
    "cel mai apropiat",
    "cea mai apropiata",
    "cel mai aproape",
    "cea mai aproape",
)


def phrase(text: str) -> tuple[str, ...]:
    """The normalised word tuple of a label (empty for a label with no word characters)."""
    return tuple(normalize(text).split())


def attribute_labels(poi: Poi) -> list[str]:
    """The lexical values Step 4 scores: string and number values; a true flag counts by its key."""
    out: list[str] = []
    for key, value in poi.attributes.items():
        if isinstance(value, bool):
            # "seating: true" is found by the word "seating", not by the word "true".
            if value:
                out.append(str(key))
        elif isinstance(value, str | int | float):
            out.append(str(value))
    return out


def class_aliases(class_name: str) -> list[str]:
    """A class is mentioned by its full name or by its head noun ("potted plant" -> "plant")."""
    words = phrase(class_name)
    if not words:
        return []
    full = " ".join(words)
    return [full] if len(words) == 1 else [full, words[-1]]


T = TypeVar("T")


class PhraseIndex(Generic[T]):
    """Labels keyed by their first word; `find` reports each label occurring in a word list."""

    def __init__(self, entries: Iterable[tuple[tuple[str, ...], T]]) -> None:
        by_first: dict[str, dict[tuple[str, ...], list[T]]] = {}
        for words, payload in entries:
            if words:
                by_first.setdefault(words[0], {}).setdefault(words, []).append(payload)
        # Longest phrases first, so callers that want a maximal match see it first.
        self._first: dict[str, list[tuple[tuple[str, ...], tuple[T, ...]]]] = {
            w: sorted(((p, tuple(v)) for p, v in d.items()), key=lambda pv: (-len(pv[0]), pv[0]))
            for w, d in by_first.items()
        }

    def find(self, words: Sequence[str]) -> list[tuple[int, int, tuple[T, ...]]]:
        """(start, end, payloads) for every occurrence of every label, in word order."""
        first = self._first
        hits: list[tuple[int, int, tuple[T, ...]]] = []
        n = len(words)
        for i, w in enumerate(words):
            cands = first.get(w)
            if cands is None:
                continue
            for p, payloads in cands:
                k = len(p)
                if k == 1 or (i + k <= n and tuple(words[i : i + k]) == p):
                    hits.append((i, i + k, payloads))
        return hits

    def payloads(self, words: Sequence[str]) -> set[T]:
        """The payloads of every label occurring at least once (a label counts once)."""
        found: set[T] = set()
        for _, _, ps in self.find(words):
            found.update(ps)
        return found


class Labels:
    """Everything Steps 1-6 look up, compiled once per environment."""

    def __init__(self, env: Environment) -> None:
        self.env = env
        pois = env.pois
        self.names = PhraseIndex((phrase(n.name), nid) for nid, n in sorted(env.nodes.items()))
        # Reverse containment (instruction inside a name): every contiguous span of every name.
        spans: dict[str, set[int]] = {}
        for nid, n in env.nodes.items():
            ws = phrase(n.name)
            for i in range(len(ws)):
                for j in range(i + 1, len(ws) + 1):
                    spans.setdefault(" ".join(ws[i:j]), set()).add(nid)
        self.name_spans = {k: tuple(sorted(v)) for k, v in spans.items()}
        self.obj_ids = PhraseIndex((phrase(p.obj_id), i) for i, p in enumerate(pois))
        # An attribute counts once per (POI, attribute), so the payload is the attribute itself.
        self.attributes = PhraseIndex(
            (phrase(value), (i, k))
            for i, p in enumerate(pois)
            for k, value in enumerate(attribute_labels(p))
        )
        self.classes = PhraseIndex(
            (phrase(alias), p.class_name)
            for p in sorted({p.class_name: p for p in pois}.values(), key=lambda p: p.class_name)
            for alias in class_aliases(p.class_name)
        )
        self.instances: dict[str, tuple[int, ...]] = {}
        for i, p in enumerate(pois):
            self.instances[p.class_name] = (*self.instances.get(p.class_name, ()), i)
        self.proximity = PhraseIndex((phrase(k), k) for k in PROXIMITY)

    def node_name(self, node_id: int) -> str:
        """The graph name of a node."""
        return self.env.nodes[node_id].name

    def poi(self, index: int) -> Poi:
        """A static POI by its index in the environment."""
        return self.env.pois[index]
