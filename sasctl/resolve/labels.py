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
from sasctl.env.load import gc_paused
from sasctl.resolve.spatial import NearestIndex, Ranked, rank_all
from sasctl.text import normalize, normalize_many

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


def _labels(texts: list[str]) -> list[tuple[str, ...]]:
    # Labels unique to one node or object (names, obj_ids) would only churn the text cache.
    return [tuple(t.split()) for t in normalize_many(texts)]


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
    """Labels keyed by their whole word tuple; `find` reports each label occurring in a word list.

    A lookup per (start word, label length) makes `find` cost the same on a 100,000-node map as
    on the FIIR corridor: there are few distinct label lengths, however many labels share a
    first word ("plant 1" ... "plant 20000").
    """

    def __init__(self, entries: Iterable[tuple[tuple[str, ...], T]]) -> None:
        by_words: dict[tuple[str, ...], list[T]] = {}
        for words, payload in entries:
            if words:
                by_words.setdefault(words, []).append(payload)
        self._phrases = {p: tuple(v) for p, v in by_words.items()}
        # A label can only start at one of these words: most instruction words start none.
        self._first = frozenset(p[0] for p in by_words)
        # Longest first, so callers that want a maximal match see it first.
        self._lengths = sorted({len(p) for p in by_words}, reverse=True)

    def find(self, words: Sequence[str]) -> list[tuple[int, int, tuple[T, ...]]]:
        """(start, end, payloads) for every occurrence of every label, in word order."""
        first = self._first
        if first.isdisjoint(words):
            return []
        get = self._phrases.get
        hits: list[tuple[int, int, tuple[T, ...]]] = []
        n = len(words)
        ws = tuple(words)
        for i in range(n):
            if ws[i] not in first:
                continue
            for k in self._lengths:
                if i + k <= n:
                    payloads = get(ws[i : i + k])
                    if payloads is not None:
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
        with gc_paused():  # a fleet map's labels are a million small objects, none garbage
            self._compile(env)

    def _compile(self, env: Environment) -> None:
        pois = env.pois
        ids = sorted(env.nodes)
        name_words = dict(zip(ids, _labels([env.nodes[nid].name for nid in ids]), strict=True))
        self.names = PhraseIndex((ws, nid) for nid, ws in name_words.items())
        # Reverse containment (instruction inside a name): every contiguous span of every name
        # but the whole name, which `names` already finds (an instruction equal to a name
        # contains it), and both callers take the union. Ids arrive ascending, so each tuple is
        # sorted; a name repeating a word repeats an id, which the callers' sets absorb.
        spans: dict[str, list[int]] = {}
        for nid, ws in name_words.items():
            n = len(ws)
            if n < 2:
                continue
            for w in ws:
                spans.setdefault(w, []).append(nid)
            for k in range(2, n):
                for i in range(n - k + 1):
                    spans.setdefault(" ".join(ws[i : i + k]), []).append(nid)
        self.name_spans = {k: tuple(v) for k, v in spans.items()}
        self.obj_ids = PhraseIndex(
            (ws, i) for i, ws in enumerate(_labels([p.obj_id for p in pois]))
        )
        # An attribute counts once per (POI, attribute), so the payload is the attribute itself.
        attrs = [((i, k), v) for i, p in enumerate(pois) for k, v in enumerate(attribute_labels(p))]
        self.attributes = PhraseIndex(
            zip(_labels([v for _, v in attrs]), (at for at, _ in attrs), strict=True)
        )
        self.classes = PhraseIndex(
            (phrase(alias), p.class_name)
            for p in sorted({p.class_name: p for p in pois}.values(), key=lambda p: p.class_name)
            for alias in class_aliases(p.class_name)
        )
        instances: dict[str, list[int]] = {}
        for i, p in enumerate(pois):
            instances.setdefault(p.class_name, []).append(i)
        self.instances = {c: tuple(v) for c, v in instances.items()}
        self.proximity = PhraseIndex((phrase(k), k) for k in PROXIMITY)
        self._near = {
            c: NearestIndex([(pois[i].x, pois[i].y, i) for i in inst])
            for c, inst in self.instances.items()
        }

    def nearest_two(self, class_name: str, x: float, y: float) -> Ranked:
        """(distance, POI index) of the two instances of a class nearest (x, y) (Step 6)."""
        return self._near[class_name].nearest_two(x, y)

    def ranked(self, class_name: str, x: float, y: float) -> Ranked:
        """Every instance of a class by distance from (x, y) (what --explain lists)."""
        return rank_all(self._near[class_name].points, x, y)

    def node_name(self, node_id: int) -> str:
        """The graph name of a node."""
        return self.env.nodes[node_id].name

    def poi(self, index: int) -> Poi:
        """A static POI by its index in the environment."""
        return self.env.pois[index]
