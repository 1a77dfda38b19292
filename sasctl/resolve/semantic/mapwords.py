"""What a map says, as words: the classes it names outright, the words naming each node, each
POI's naming attribute values, the cues that set one instance apart from its class, and every
word its labels use. Built once per `SemanticStep`."""

from __future__ import annotations

from collections.abc import Sequence

from sasctl.env import Environment
from sasctl.resolve.labels import PhraseIndex, class_aliases, phrase
from sasctl.resolve.lexicon import CLASS_SYNONYMS
from sasctl.resolve.semantic.affordances import NAMING_KEYS, PLACEHOLDERS, Vocabulary, naming
from sasctl.text import STOPWORDS, normalize


def mention_index(env: Environment) -> PhraseIndex[str]:
    """Words that name a class of this map outright: its name, head noun and synonyms."""
    classes = sorted({p.class_name for p in env.pois})
    own = [(phrase(a), c) for c in classes for a in class_aliases(c)]
    syn = [(phrase(w), c) for c in classes for w in CLASS_SYNONYMS.get(c, ())]
    return PhraseIndex([*own, *syn])


def node_words(env: Environment) -> dict[int, frozenset[str]]:
    """The words that name each node: its name, its POIs' obj_ids, classes and class synonyms."""
    out: dict[int, set[str]] = {n: set(normalize(v.name).split()) for n, v in env.nodes.items()}
    for p in env.pois:
        names = [p.obj_id, *class_aliases(p.class_name), *CLASS_SYNONYMS.get(p.class_name, ())]
        out.setdefault(p.nearest_node_id, set()).update(
            w for n in names for w in normalize(n).split()
        )
    return {n: frozenset(ws - STOPWORDS) for n, ws in out.items()}


def words_of(phrases: Sequence[str]) -> set[str]:
    return {w for p in phrases for w in normalize(p).split()}


def instance_cues(env: Environment, vocab: Vocabulary) -> dict[int, frozenset[str]]:
    """POI index -> the words of its naming attribute values and their `values` phrases."""
    out: dict[int, frozenset[str]] = {}
    for i, p in enumerate(env.pois):
        words: set[str] = set()
        for key, value in p.attributes.items():
            if key not in NAMING_KEYS or not isinstance(value, str):
                continue
            if value.strip().lower() in PLACEHOLDERS:
                continue
            words.update(normalize(value).split())
            words.update(words_of(vocab.values.get(naming(value), ())))
        out[i] = frozenset(words - STOPWORDS)
    return out


def distinct_cues(env: Environment, cues: dict[int, frozenset[str]]) -> dict[int, frozenset[str]]:
    """Node -> the cue words of its POIs that no other POI of the same class has."""
    by_class: dict[str, list[int]] = {}
    for i, p in enumerate(env.pois):
        by_class.setdefault(p.class_name, []).append(i)
    out: dict[int, set[str]] = {}
    for idx in by_class.values():
        for i in idx:
            others = {w for j in idx if j != i for w in cues.get(j, ())}
            own = cues.get(i, frozenset()) - others
            if own and len(idx) > 1:
                out.setdefault(env.pois[i].nearest_node_id, set()).update(own)
    return {n: frozenset(ws) for n, ws in out.items()}


def label_words(env: Environment) -> frozenset[str]:
    words: set[str] = set()
    for n in env.nodes.values():
        words.update(normalize(n.name).split())
    for p in env.pois:
        words.update(normalize(p.obj_id).split())
        for v in p.attributes.values():
            if isinstance(v, str):
                words.update(normalize(v).split())
    return frozenset(words)
