"""The environment's names compiled for Steps 1-6: node names, obj_ids, attribute values, classes.

Every label is normalised once (§4.2) into a word tuple. "Label L appears in instruction I" means
L's words occur contiguously in I's normalised words, which is exactly `f" {L} " in f" {I} "` on
the normalised strings: containment on word boundaries, so "cb20" does not match "cb204".
A `PhraseIndex` answers "which labels occur in these words" in one pass over the words instead of
one substring scan per label.
"""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Callable, Hashable, Iterable, Sequence
from functools import partial
from itertools import chain, compress, repeat
from operator import attrgetter, itemgetter
from pathlib import Path
from typing import Any, Generic, TypeVar

from sasctl import cache, text
from sasctl.env import Environment, Poi, world
from sasctl.env.load import gc_paused
from sasctl.env.model import PoiRows
from sasctl.resolve import spatial
from sasctl.resolve.spatial import NearestIndex, Ranked, rank_all
from sasctl.text import normalize, normalize_lines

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


def _lines(texts: list[str]) -> list[str]:
    # Labels unique to one node or object (names, obj_ids) would only churn the text cache.
    return normalize_lines(texts)


def _repeating_lines(texts: list[str]) -> list[str]:
    """`_lines` for texts that repeat (attribute values: "small", "window"): each distinct
    text is normalised once."""
    distinct = list(dict.fromkeys(texts))
    lines = dict(zip(distinct, normalize_lines(distinct), strict=True))
    return list(map(lines.__getitem__, texts))


K = TypeVar("K", bound=Hashable)
T = TypeVar("T")


def grouped(keys: Sequence[K], payloads: Sequence[T]) -> dict[K, tuple[T, ...]]:
    """Each key with the payloads beside it, in order.

    Most labels of a fleet map are unique (names, obj_ids), so the keys go into a dict in one
    C-level pass and only the keys that repeat are collected in Python: a loop over every
    entry was a third of indexing a 100,000-node map.
    """
    out: dict[K, tuple[T, ...]] = dict(zip(keys, zip(payloads, strict=True), strict=True))
    if len(out) < len(keys):
        repeats = {k for k, n in Counter(keys).items() if n > 1}
        groups: dict[K, list[T]] = {k: [] for k in repeats}
        for k, p in compress(zip(keys, payloads, strict=True), map(repeats.__contains__, keys)):
            groups[k].append(p)
        out.update((k, tuple(v)) for k, v in groups.items())
    return out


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


class PhraseIndex(Generic[T]):
    """Labels keyed by their whole word tuple; `find` reports each label occurring in a word list.

    A lookup per (start word, label length) makes `find` cost the same on a 100,000-node map as
    on the FIIR corridor: there are few distinct label lengths, however many labels share a
    first word ("plant 1" ... "plant 20000").
    """

    # Set by `lazy`: the labels (normalised texts) and their payloads, until the index is built.
    _pending: tuple[Sequence[str], Sequence[T] | Callable[[], Sequence[T]]] | None = None

    def __init__(self, entries: Iterable[tuple[tuple[str, ...], T]]) -> None:
        pairs = list(entries)
        self._index([w for w, _ in pairs], [p for _, p in pairs])

    @classmethod
    def lazy(
        cls,
        lines: Sequence[str],
        payloads: Sequence[T] | Callable[[], Sequence[T]],
        repeating: bool = False,
    ) -> PhraseIndex[T]:
        """The index of lines[i] (a normalised text) -> payloads[i] (or payloads()[i]), built by
        the first `find` whose words hold a label's first word: until then only the first
        words are kept (`repeating`: the lines repeat, so take them from the distinct ones).

        A fleet map's 100,000 node names are a fifth of indexing it, and an instruction none
        of whose words starts a name ("take me to the closest plant") never needs them.
        """
        index = cls.__new__(cls)
        texts = dict.fromkeys(lines) if repeating else lines
        index._first = frozenset(map(itemgetter(0), map(str.partition, texts, repeat(" "))))
        index._first -= {""}
        index._pending = (lines, payloads)
        return index

    def build(self) -> None:
        """Build a lazy index now (nothing for a built one)."""
        pending = self._pending
        if pending is not None:
            lines, payloads = pending
            labels = list(map(tuple, map(str.split, lines)))
            self._index(labels, payloads() if callable(payloads) else payloads)
            self._pending = None

    def _index(self, labels: Sequence[tuple[str, ...]], payloads: Sequence[T]) -> None:
        phrases = grouped(labels, payloads)
        phrases.pop((), None)  # a label without word characters is never found
        self._phrases = phrases
        # A label can only start at one of these words: most instruction words start none.
        self._first = frozenset(map(itemgetter(0), phrases))
        # Longest first, so callers that want a maximal match see it first.
        self._lengths = sorted(set(map(len, phrases)), reverse=True)

    def find(self, words: Sequence[str]) -> list[tuple[int, int, tuple[T, ...]]]:
        """(start, end, payloads) for every occurrence of every label, in word order."""
        first = self._first
        if first.isdisjoint(words):
            return []
        if self._pending is not None:
            self.build()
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


# A fleet map's compiled labels are cached (`sasctl.cache`) under its content key and the source
# of what compiles them: these modules, and the one deriving metadata POIs.
CACHE_KIND = "labels"
_COMPILERS = tuple(
    str(Path(m.__file__ or "")) for m in (sys.modules[__name__], spatial, text, world)
)
_STATE = frozenset(
    ("names", "name_spans", "obj_ids", "attributes", "classes", "instances", "proximity", "_near")
)


class Labels:
    """Everything Steps 1-6 look up, compiled once per environment (a fleet map's once)."""

    def __init__(self, env: Environment) -> None:
        self.env = env
        with gc_paused():  # a fleet map's labels are a million small objects, none garbage
            if env.content_key is None or not cache.enabled():
                self._compile(env)
                return
            digest = cache.key((env.content_key.encode(),), _COMPILERS)
            if digest is None:
                self._compile(env)
                return
            state = cache.load(CACHE_KIND, digest)
            if type(state) is dict and set(state) == _STATE:
                self.__dict__.update(state)
                self._xy: tuple[Sequence[float], Sequence[float]] | None = None  # not kept
                return
            self._compile(env)
            self.complete()  # a cached entry serves every later run whole
            cache.store(CACHE_KIND, digest, {k: vars(self)[k] for k in sorted(_STATE)})

    def _compile(self, env: Environment) -> None:
        pois = env.pois
        ids = sorted(env.nodes)
        nodes = env.nodes
        name_lines = _lines(list(map(_NAME, map(nodes.__getitem__, ids))))
        # Names, obj_ids and attribute values are built where an instruction first holds one of
        # their first words (`PhraseIndex.lazy`).
        self.names = PhraseIndex.lazy(name_lines, ids)
        self.name_spans = NameSpans(ids, name_lines)
        obj_lines = _lines(list(_column(pois, "obj_id")))
        self.obj_ids = PhraseIndex.lazy(obj_lines, range(len(pois)))
        # An attribute counts once per (POI, attribute), so the payload is the attribute itself.
        self.attributes = PhraseIndex.lazy(
            _repeating_lines(_attribute_values(pois)),
            partial(_attribute_places, pois),
            repeating=True,
        )
        self.instances = grouped(_column(pois, "class_name"), range(len(pois)))
        self.classes = PhraseIndex(
            (phrase(alias), c) for c in sorted(self.instances) for alias in class_aliases(c)
        )
        self.proximity = PhraseIndex((phrase(k), k) for k in PROXIMITY)
        # Step 6's index of a class is built when a pose first asks for that class: on a fleet
        # map the grids are a fifth of indexing, and most instructions never reach Step 6.
        self._near: dict[str, NearestIndex] = {}
        self._xy = None  # the POIs' x and y, read on the first Step 6

    def complete(self) -> None:
        """Build every index now that is otherwise built on first use (before the labels are
        cached, and for the bench's "every index" row)."""
        for index in (self.names, self.obj_ids, self.attributes):
            index.build()
        self.name_spans.build()
        for c in self.instances:
            self._nearest(c)

    def _nearest(self, class_name: str) -> NearestIndex:
        near = self._near.get(class_name)
        if near is None:
            if self._xy is None:  # once per Labels, not per class (a tuple of POIs is read)
                self._xy = _column(self.env.pois, "x"), _column(self.env.pois, "y")
            xs, ys = self._xy
            inst = self.instances[class_name]
            near = self._near[class_name] = NearestIndex([(xs[i], ys[i], i) for i in inst])
        return near

    def nearest_two(self, class_name: str, x: float, y: float) -> Ranked:
        """(distance, POI index) of the two instances of a class nearest (x, y) (Step 6)."""
        return self._nearest(class_name).nearest_two(x, y)

    def ranked(self, class_name: str, x: float, y: float) -> Ranked:
        """Every instance of a class by distance from (x, y) (what --explain lists)."""
        return rank_all(self._nearest(class_name).points, x, y)

    def node_name(self, node_id: int) -> str:
        """The graph name of a node."""
        return self.env.nodes[node_id].name

    def poi(self, index: int) -> Poi:
        """A static POI by its index in the environment."""
        return self.env.pois[index]


class NameSpans:
    """Reverse containment (instruction inside a name): the nodes whose name holds a text as
    a contiguous span of its words, short of the whole name, which `names` already finds (an
    instruction equal to a name contains it), and both callers take the union.

    A span is shorter than its name, so a text of at least as many words as the longest name
    is in none, and is answered without the index; the index (a fleet map's 200,000 spans,
    an eighth of loading it) is built for the first text short enough to need it.
    """

    __slots__ = ("_ids", "_longest", "_names", "_spans")

    def __init__(self, ids: list[int], names: list[str]) -> None:
        """`names[i]`: the normalised name of node `ids[i]`."""
        self._ids, self._names = ids, names
        self._longest = max(map(str.count, names, repeat(" ")), default=-1) + 1  # words
        self._spans: dict[str, tuple[int, ...]] | None = None

    def build(self) -> dict[str, tuple[int, ...]]:
        """The index of every span (built once)."""
        spans = self._spans
        if spans is None:  # two threads may both build it: each builds the same
            words = list(map(tuple, map(str.split, self._names)))
            spans = self._spans = _name_spans(self._ids, words)
        return spans

    # A cached entry holds the built index alone (the names it is built from are not needed).
    def __getstate__(self) -> tuple[int, dict[str, tuple[int, ...]]]:
        return self._longest, self.build()

    def __setstate__(self, state: tuple[int, dict[str, tuple[int, ...]]]) -> None:
        self._longest, self._spans = state
        self._ids, self._names = [], []

    def get(self, norm: str, default: tuple[int, ...] = ()) -> tuple[int, ...]:
        """The nodes whose name holds `norm` (a normalised text) as a shorter span."""
        if self._spans is None and norm.count(" ") + 1 >= self._longest:
            return default
        return self.build().get(norm, default)


def _name_spans(ids: list[int], names: list[tuple[str, ...]]) -> dict[str, tuple[int, ...]]:
    """Every contiguous span of every name but the whole name, with the ids of the names
    holding it. Ids arrive ascending, so each tuple is sorted; a name repeating a word repeats
    an id, which the callers' sets absorb."""
    multi = [(nid, ws) for nid, ws in zip(ids, names, strict=True) if len(ws) >= 2]
    spans = [w for _, ws in multi for w in ws]  # the one-word spans, most of them
    owners = [nid for nid, ws in multi for _ in ws]
    for nid, ws in multi:
        n = len(ws)
        for k in range(2, n):
            for i in range(n - k + 1):
                spans.append(" ".join(ws[i : i + k]))
                owners.append(nid)
    return grouped(spans, owners)


_NAME = attrgetter("name")


def _column(pois: Sequence[Poi], name: str) -> Sequence[Any]:
    """One field of every POI: a fleet map's column as loaded (no `Poi` built), else read."""
    if isinstance(pois, PoiRows):
        return pois.column(name)
    return list(map(attrgetter(name), pois))


def _plain_attributes(pois: Sequence[Poi]) -> tuple[Sequence[dict[str, object]], list[object]]:
    """Each POI's attributes and all their values, in POI order."""
    dicts = _column(pois, "attributes")
    return dicts, list(chain.from_iterable(map(dict.values, dicts)))


def _attribute_values(pois: Sequence[Poi]) -> list[str]:
    """The label of every attribute Step 4 scores, in POI order (`_attribute_places` order)."""
    _, values = _plain_attributes(pois)
    if set(map(type, values)) <= {str}:  # every value is its own label
        return values  # type: ignore[return-value]  # all str, just checked
    return [v for p in pois for v in attribute_labels(p)]


def _attribute_places(pois: Sequence[Poi]) -> list[tuple[int, int]]:
    """(POI index, attribute index) of every label `_attribute_values` lists, in its order."""
    dicts, values = _plain_attributes(pois)
    if set(map(type, values)) <= {str}:
        lens = list(map(len, dicts))
        poi_at = chain.from_iterable(map(repeat, range(len(dicts)), lens))
        return list(zip(poi_at, chain.from_iterable(map(range, lens)), strict=True))
    return [(i, k) for i, p in enumerate(pois) for k in range(len(attribute_labels(p)))]
