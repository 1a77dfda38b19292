"""Negation and exclusion in English and Romanian: "don't take me to the restroom", "anywhere
except cb204", "nu mă duce la toaletă", "oriunde în afară de cb204".

Algorithm 1 has no notion of negation: one extra "never" barely moves Step 0's Jaccard score
(6/7 against the promoted example), so "never go to a place to take a short break for personal
needs" resolves to the toilet, and Step 2 sends "anywhere except cb204" to cb204. The resolver
asks this module first and escalates on any marker.

Matching is on normalised words (diacritics stripped), so "fără", "fara", "FĂRĂ" are one marker.
A marker's scope is the words after it up to the end of its clause (punctuation or a word such
as "but", "instead", "dar", "ci"); postfix markers ("cb204 is off limits") scope backwards.
Restrictive constructions ("nu ... decât X" = only X, "nowhere but X") are negations for safety
(they still escalate) but name no excluded place.
"""

from __future__ import annotations

import bisect
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import pairwise

from sasctl.text import fold

# Markers whose scope is what follows them. Multi-word markers are listed in full so the longest
# one is reported ("nu ma duce" rather than "nu").
_PREFIX_EN = (
    "not", "no", "never", "nor", "neither", "none", "nowhere", "without", "except", "excepting",
    "exclude", "excluding", "except for", "avoid", "avoiding", "skip", "skipping",
    "anywhere but", "anywhere except", "anything but", "everywhere but", "everywhere except",
    "anywhere other than", "somewhere other than", "other than", "rather than", "instead of",
    "apart from", "aside from", "besides", "away from", "far from", "far away from",
    "stay away from", "keep away from", "keep me away from", "steer clear of", "anywhere else",
    "stay out of", "keep out of", "keep me out of", "refrain from", "hold off on",
    "keep clear of", "keep off", "stay off", "stop going", "forget", "forget about", "cancel",
    "rule out", "leave out", "omit", "omitting", "bypass", "bypassing", "pass on",
    "somewhere else", "elsewhere", "cannot", "dont", "doesnt", "didnt", "cant", "wont", "isnt",
    "arent", "wasnt", "shouldnt", "wouldnt", "couldnt", "mustnt",
    "don t", "doesn t", "didn t", "can t", "won t", "isn t", "aren t", "wasn t", "weren t",
    "shouldn t", "wouldn t", "couldn t", "mustn t", "haven t", "hasn t", "needn t", "ain t",
    # "n't" typed (or tokenised) apart from its verb: "do n't", "ca n't", "is n't".
    "n t",
)  # fmt: skip
_PREFIX_RO = (
    "nu", "nici", "niciodata", "nicaieri", "fara", "in afara de", "in afara", "cu exceptia",
    "exceptand", "excluzand", "evita", "eviti", "evitand", "evitati", "ocoleste", "ocolind",
    "altundeva", "altundeva decat", "mai putin", "departe de", "in loc de", "nu ma duce",
    "nu merge", "nu mergi", "nu vreau", "dar nu", "oriunde dar nu", "oricunde dar nu",
    "oriunde in afara de", "oricunde in afara de", "oriunde cu exceptia", "sa nu",
    "fereste ma de", "fereste te de", "fereste de", "nicidecum", "in niciun caz",
    "sub nicio forma", "renunta la", "renuntam la", "renuntati la", "n as", "n am", "n ai",
)  # fmt: skip
# Markers whose scope is what precedes them in the clause.
_POSTFIX = (
    "off limits", "is off limits", "forbidden", "is forbidden", "prohibited", "out of bounds",
    "interzis", "interzisa", "este interzis", "este interzisa", "e interzis", "e interzisa",
    "is a no go", "no go", "a miss",
)  # fmt: skip
# "nu ... decat X" (only X) and "nowhere but X" restrict rather than exclude.
_RESTRICTIVE_TAIL = frozenset({"decat"})
_RESTRICTIVE_PREFIX = frozenset({"nowhere", "nicaieri"})
_RESTRICTIVE_NEXT = frozenset({"but", "except", "else", "other", "decat"})
# Exclusion prepositions take a noun phrase: their scope also ends at the next verb, so in
# "instead of cb202 go to cb204" only cb202 is excluded. Verbal negations ("don't go to the
# place to take a break") run to the end of the clause.
_NOUN_SCOPE = frozenset(
    (
        "except", "excepting", "except for", "excluding", "exclude", "without", "other than",
        "rather than", "instead of", "apart from", "aside from", "besides", "anywhere but",
        "anything but", "everywhere but", "anywhere except", "everywhere except",
        "anywhere other than", "somewhere other than", "away from", "far from", "far away from",
        "stay away from", "keep away from", "keep me away from", "steer clear of",
        "stay out of", "keep out of", "keep me out of", "hold off on", "fereste ma de",
        "fereste te de", "fereste de", "keep clear of", "keep off", "stay off", "rule out",
        "leave out", "omit", "omitting", "bypass", "bypassing", "pass on", "renunta la",
        "renuntam la", "renuntati la", "somewhere else", "anywhere else", "elsewhere", "fara",
        "in afara de", "in afara",
        "cu exceptia", "exceptand", "excluzand", "altundeva", "altundeva decat", "mai putin",
        "departe de", "in loc de", "oriunde in afara de", "oricunde in afara de",
        "oriunde cu exceptia",
    )
)  # fmt: skip
# Markers that exclude the area around a place, not the place: only L3b knows how far.
AREA_MARKERS = frozenset(
    (
        "away from", "far from", "far away from", "stay away from", "keep away from",
        "keep me away from", "steer clear of", "keep clear of", "departe de", "fereste ma de",
        "fereste te de", "fereste de",
    )
)  # fmt: skip
# "a place to take a short break": an infinitive after a place word describes the excluded
# place, so it does not end the noun phrase ("instead of cb202 I want to go to cb204" still does).
_PLACE_WORDS = frozenset("place somewhere spot room area space".split())
_VERBS = frozenset(
    "go take bring head move drive navigate walk come get lead guide send "
    "mergi merge mergeti du duce duceti condu conduce ia hai vino".split()
)
# Markers that, alone before a comma at the start of a clause, answer rather than negate
# ("no, not the men's, the other one").
_INTERJECTIONS = frozenset({"no", "nu"})
# Words that end a marker's scope (the start of a new clause); punctuation does too.
_BREAK_WORDS = frozenset(
    "but instead rather then however though although whereas ci dar iar apoi insa".split()
)
# A dash between spaces, an en or an em dash ends a clause as a comma does ("Not CB203 — CB204").
_CLAUSE = re.compile(r"\w+|[,.;:!?()\[\]\u2013\u2014]|(?<=\s)-(?=\s)")
_PUNCT_BREAK = frozenset(",.;:!?()[]-\u2013\u2014")


def _index(phrases: Sequence[str]) -> dict[str, list[tuple[str, ...]]]:
    out: dict[str, list[tuple[str, ...]]] = {}
    for p in sorted(set(phrases), key=lambda s: (-len(s.split()), s)):  # longest first
        ws = tuple(p.split())
        out.setdefault(ws[0], []).append(ws)
    return out


_PREFIX_INDEX = _index(_PREFIX_EN + _PREFIX_RO)
_POSTFIX_INDEX = _index(_POSTFIX)
MARKER_WORDS = frozenset(_PREFIX_INDEX) | frozenset(_POSTFIX_INDEX)
# `has_marker` by hashing alone: a one-word marker is a marker wherever it occurs, and a longer
# one needs its first two words side by side. Most instructions hold a first word of some
# marker ("a" of "a miss", "in" of "in afara de"), so the first words alone would send nearly
# every instruction through the full match.
_ONE_WORD = frozenset(
    p[0]
    for index in (_PREFIX_INDEX, _POSTFIX_INDEX)
    for ps in index.values()
    for p in ps
    if len(p) == 1
)
_FIRST_PAIRS = frozenset(
    p[:2]
    for index in (_PREFIX_INDEX, _POSTFIX_INDEX)
    for ps in index.values()
    for p in ps
    if len(p) > 1
)


@dataclass(frozen=True, slots=True)
class Marker:
    """One negation marker found in an instruction: its words, position and scope."""

    text: str
    start: int
    end: int  # exclusive word index
    postfix: bool
    scope: tuple[str, ...]  # the negated words (empty for restrictive markers)
    # "No, take me to the other one": an answer opening a clause, negating no words.
    interjection: bool = False


@dataclass(frozen=True, slots=True)
class Negation:
    """All markers of an instruction; `markers` is what the decision logs as negation_markers."""

    found: tuple[Marker, ...]

    @property
    def markers(self) -> tuple[str, ...]:
        """Marker texts in order of appearance."""
        return tuple(m.text for m in self.found)


def _matches(
    index: dict[str, list[tuple[str, ...]]], words: Sequence[str]
) -> list[tuple[int, int, str]]:
    """Non-overlapping (start, end, text) occurrences, longest first at each position."""
    hits: list[tuple[int, int, str]] = []
    i, n = 0, len(words)
    while i < n:
        for phrase in index.get(words[i], ()):
            k = len(phrase)
            if tuple(words[i : i + k]) == phrase:
                hits.append((i, i + k, " ".join(phrase)))
                i += k
                break
        else:
            i += 1
    return hits


def has_marker(words: Sequence[str]) -> bool:
    """Fast test on normalised words: does any negation marker occur?"""
    if not _ONE_WORD.isdisjoint(words):
        return True  # a one-word marker matches, or a longer marker covering it does
    if _FIRST_PAIRS.isdisjoint(pairwise(words)):
        return False
    return bool(_matches(_PREFIX_INDEX, words) or _matches(_POSTFIX_INDEX, words))


def _clause_words(text: str) -> list[str]:
    return _CLAUSE.findall(fold(text).replace("_", " "))


def words_before(text: str, marker: Marker) -> list[str]:
    """The words of `marker`'s clause before it ("the chair" of "the chair isn't comfortable"):
    what a negated state is said of."""
    tokens = _clause_words(text)
    head = tokens[: marker.start] if marker.start <= len(tokens) else []
    k = max((i for i, t in enumerate(head) if _is_break(t)), default=-1)
    return [t for t in head[k + 1 :] if t not in _PUNCT_BREAK]


def _is_break(token: str) -> bool:
    return token in _PUNCT_BREAK or token in _BREAK_WORDS


def _describes_place(tokens: list[str], i: int) -> bool:
    return i >= 2 and tokens[i - 1] == "to" and tokens[i - 2] in _PLACE_WORDS


def _restrictive(tokens: list[str], start: int, end: int) -> bool:
    first = tokens[start]
    if first in _RESTRICTIVE_PREFIX and end < len(tokens) and tokens[end] in _RESTRICTIVE_NEXT:
        return True
    if first != "nu":
        return False
    for t in tokens[end:]:
        if t in _PUNCT_BREAK:
            return False
        if t in _RESTRICTIVE_TAIL:
            return True
    return False


@lru_cache(maxsize=1024)
def analyse(text: str) -> Negation | None:
    """Markers and their scopes, or None when the instruction negates nothing."""
    tokens = _clause_words(text)
    words = [t for t in tokens if t not in _PUNCT_BREAK]
    if MARKER_WORDS.isdisjoint(words):
        return None
    # Markers are matched clause-internally, so "no, go to cb204" still counts "no". A marker
    # split by punctuation ("anywhere, but ...") is still a marker: `has_marker` sees words
    # only, and whatever it flags must escalate, so fall back to the bare words.
    found = _markers(tokens) or _markers(words)
    return Negation(tuple(sorted(found, key=lambda m: m.start))) if found else None


def _markers(tokens: list[str]) -> list[Marker]:
    found: list[Marker] = []
    prefix_hits = _matches(_PREFIX_INDEX, tokens)
    covered = {i for s, e, _ in prefix_hits for i in range(s, e)}
    postfix_hits = [h for h in _matches(_POSTFIX_INDEX, tokens) if h[0] not in covered]
    # "nowhere except X" / "nicaieri in afara de X": the marker after "nowhere" restricts too.
    starts = {s: e for s, e, _ in prefix_hits}
    pairs = [(s, e) for s, e in starts.items() if tokens[s] in _RESTRICTIVE_PREFIX and e in starts]
    quiet = {i for pair in pairs for i in pair}
    # A scope also ends where the next marker begins (its words are that marker's scope, and
    # the forbidden nodes are the union): with a scope running to the end of the clause,
    # "don't " typed 1,000 times cost a thousand clause-long scopes, seconds per instruction.
    bounds = sorted({s for s, _, _ in prefix_hits} | {s for s, _, _ in postfix_hits})
    for start, end, phrase in prefix_hits:
        if start in quiet or _restrictive(tokens, start, end):
            found.append(Marker(phrase, start, end, False, ()))
            continue
        stop = end
        limit = next((b for b in bounds[bisect.bisect_right(bounds, start) :] if b >= end), None)
        limit = len(tokens) if limit is None else limit
        noun = phrase in _NOUN_SCOPE
        while stop < limit and not _is_break(tokens[stop]):
            if (
                noun
                and stop > end
                and tokens[stop] in _VERBS
                and not _describes_place(tokens, stop)
            ):
                break
            stop += 1
        opens = start == 0 or tokens[start - 1] in _PUNCT_BREAK
        alone = (
            phrase in _INTERJECTIONS and stop == end and end < len(tokens) and opens
            and tokens[end] in _PUNCT_BREAK
        )  # fmt: skip
        found.append(Marker(phrase, start, end, False, tuple(tokens[end:stop]), alone))
    ends = sorted(e for _, e, _ in prefix_hits + postfix_hits)
    for start, end, phrase in postfix_hits:
        begin = start
        i = bisect.bisect_right(ends, start) - 1
        floor = ends[i] if i >= 0 else 0
        while begin > floor and not _is_break(tokens[begin - 1]):
            begin -= 1
        found.append(Marker(phrase, start, end, True, tuple(tokens[begin:start])))
    return found


def remainder(text: str) -> str | None:
    """The instruction without its negation markers and what they negate, inner punctuation
    kept ("Not the chair, take me to the radiator" -> "take me to the radiator"); None when a
    marker restricts instead of excluding ("nowhere but X"): only L3b reads those."""
    tokens = _clause_words(text)
    found = _markers(tokens)
    if not found:
        tokens = [t for t in tokens if t not in _PUNCT_BREAK]
        found = _markers(tokens)
    cut: set[int] = set()
    for m in found:
        if m.interjection:
            cut.update(range(m.start, m.end))
            continue
        if not m.scope and not m.postfix:
            return None
        if m.postfix:
            cut.update(range(m.start - len(m.scope), m.end))
        else:
            cut.update(range(m.start, m.end + len(m.scope)))
    kept = [t for k, t in enumerate(tokens) if k not in cut]
    while kept and kept[0] in _PUNCT_BREAK:  # the comma that followed the negated words
        kept.pop(0)
    return " ".join(kept)
