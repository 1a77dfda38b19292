"""Which part of an instruction asks for the destination: its goal clause.

People name places they do not want to go to: "I left my coat by the radiator but right now I
need the gents", "after the seminar in CB203 I need to freshen up", "it's too hot next to the
radiator, take me to the window". A place named only outside the goal clause is a landmark, an
origin or an aside, not the destination, so the semantic cascade must not answer it.

The clause structure is read from three kinds of words, not from phrases of an evaluation set:

- boundaries: punctuation, contrast and sequence words ("but", "however", "so", "instead",
  "dar", "insa", "deci") and the start of a request ("take me", "I need", "where is",
  "vreau", "du-ma", "unde");
- subordinators ("after", "before", "when", "dupa", "cand"): a clause they open is background;
- request words: a clause holding one asks for something.

The goal clause is the last clause holding a request that is not background. When there is
none, or the instruction is one clause, there is no structure to go by (`goal_clause` is None)
and the cascade behaves as before.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from sasctl.text import normalize

# Punctuation that ends a clause (an apostrophe does not: "I'll", "ladies'").
CLAUSE_END = re.compile(r"[,;:.!?()\u2013\u2014]+|\s-\s")
# Words that start a new clause and are not part of it: "but", "so", "dar".
_CONTRAST = frozenset(
    "but however though although instead so then yet whereas meanwhile "
    "dar insa ci deci apoi iar totusi".split()
)
# Words that start a new clause and belong to it (the clause is about them).
_STARTS = (
    ("take",), ("bring",), ("guide",), ("lead",), ("show",), ("get", "me"), ("find",),
    ("i", "need"), ("i", "want"), ("i", "d"), ("i", "would"), ("i", "m", "looking"),
    ("i", "really"), ("i", "just"), ("i", "have", "to"), ("i", "gotta"), ("where",),
    ("i", "ll"), ("i", "will"), ("we", "need"), ("we", "want"), ("let", "me"),
    ("which", "way"),
    ("is", "there"), ("can", "you"), ("could", "you"), ("please",), ("what", "i"),
    ("vreau",), ("as", "vrea"), ("am", "nevoie"), ("du",), ("duceti",), ("condu",),
    ("unde",), ("caut",), ("trebuie",), ("arata",), ("hai",),
)  # fmt: skip
_START_HEADS = frozenset(s[0] for s in _STARTS)
# Words that open a background clause: what happened, or will, around the request.
_SUBORDINATE = frozenset(
    "after before when while since because once until as if "
    "dupa inainte cand fiindca deoarece pana daca".split()
)
# Subordinators that open a background clause in mid-sentence too ("as" and "if" do not: "as
# soon as", "see if").
_SUBORDINATE_MID = frozenset("after before when while because once until dupa inainte cand".split())
# Words that make a clause a request for a place (or a need the map may serve).
_REQUEST = frozenset(
    "take bring guide lead show get find need needs want where looking look go head wait sit "
    "rest gotta must meet vreau nevoie du duceti condu unde caut trebuie arata mergem hai "
    "vrea".split()
)


@dataclass(frozen=True, slots=True)
class Clause:
    words: tuple[str, ...]
    background: bool  # opened by a subordinator ("after the seminar in CB203")
    request: bool


def clauses(instruction: str) -> list[Clause]:
    """The instruction's clauses, in order (normalised words)."""
    out: list[Clause] = []
    for chunk in CLAUSE_END.split(instruction):
        current: list[str] = []
        words = normalize(chunk).split()
        for k, w in enumerate(words):
            if w in _CONTRAST:
                _close(out, current)
                current = []
                continue
            if current and w in _START_HEADS and _starts_at(words, k):
                _close(out, current)
                current = []
            elif len(current) > 1 and w in _SUBORDINATE_MID:
                # "wash my hands before the lab session": what follows is background.
                _close(out, current)
                current = []
            current.append(w)
        _close(out, current)
    return out


def _starts_at(words: list[str], k: int) -> bool:
    return any(tuple(words[k : k + len(s)]) == s for s in _STARTS)


def _close(out: list[Clause], words: list[str]) -> None:
    if not words:
        return
    if out and FILLER.issuperset(words):
        # "toilet please", "..., is urgent": politeness or urgency is no clause of its own.
        last = out[-1]
        out[-1] = Clause(last.words + tuple(words), last.background, last.request)
        return
    # "as vrea" (I would like) is a request, not the subordinator "as"; what is put off ("and
    # I'll go later", "the plants need watering later") is background too.
    background = (
        (words[0] in _SUBORDINATE and not _starts_at(words, 0))
        or not _LATER.isdisjoint(words)
        or words[-1] == "over"  # "the lecture's over" (not "take me over there")
    )
    request = _starts_at(words, 0) or not _REQUEST.isdisjoint(words)
    out.append(Clause(tuple(words), background, request))


# Words putting a request off, or saying what is over: not what is asked for now ("the
# lecture's over, I just want to go home").
_LATER = frozenset("later tomorrow afterwards maine ended finished".split())
# Words that add politeness or urgency, never a request of their own.
FILLER = frozenset(
    "please pls plz thanks thank you urgent urgently asap quickly quick hurry fast is it s its "
    "te rog repede urgenta multumesc".split()
)
# Words pointing back to a place named earlier: "the radiator, where is it?", "take me there".
# A goal clause holding one is not complete on its own.
_ANAPHORA = frozenset("it there them that those acolo acela aceea".split())
_BE = frozenset("is are was were s".split())


def goal_clause(
    instruction: str, names: Callable[[Sequence[str]], bool] | None = None
) -> tuple[str, ...] | None:
    """The words of the clause that asks for the destination, when the instruction has more
    than one clause and one of them is such a request that stands on its own; else None.
    `names(words)`: whether words name a place, so "go to CB203 and wait there" stands on its
    own (its "there" is the CB203 it names)."""
    parts = clauses(instruction)
    if len(parts) < 2:
        return None
    goals = [c for c in parts if c.request and not c.background]
    if not goals or _points_back(goals[-1].words, names):
        return None
    return goals[-1].words


def _points_back(
    words: tuple[str, ...], names: Callable[[Sequence[str]], bool] | None = None
) -> bool:
    """Whether the words refer to a place named before ("there" in "is there a seat" does not,
    nor in "go to CB203 and wait there")."""
    for k, w in enumerate(words):
        if w not in _ANAPHORA:
            continue
        near = {words[k - 1] if k else "", words[k + 1] if k + 1 < len(words) else ""}
        if w == "there" and not near.isdisjoint(_BE):
            continue
        if w == "that" and k + 1 < len(words):  # "the window that opens": a relative clause
            continue
        if names is not None and names(words[:k]):
            continue
        return True
    return False


def asks_for_place(text: str) -> bool:
    """Whether some clause of the text is a request ("I want fresh air", "take me to the
    radiator") or names somewhere ("somewhere warm instead"), not only a statement ("there's
    no fire, relax")."""
    return any(
        (c.request or not _SOMEWHERE.isdisjoint(c.words)) and not c.background
        for c in clauses(text)
    )


_SOMEWHERE = frozenset("somewhere anywhere place spot undeva oriunde loc".split())


# How a statement of the speaker's own state starts: "I'm freezing", "mi-e frig". Not "it's
# ...": after a negation "it" is the negated thing ("not the radiator, it's too hot").
_STATE_OPENERS = (("i", "m"), ("im",), ("i", "am"), ("mi", "e"), ("sunt",))


def states_need(text: str) -> bool:
    """Whether some clause states how the speaker is ("forget the plants, I'm freezing"): a
    need the step reads, unlike an imperative aside ("relax")."""
    for c in clauses(text):
        opens = any(c.words[: len(o)] == o and len(c.words) > len(o) for o in _STATE_OPENERS)
        if opens and not c.background:
            return True
    return False


# How a clause about the negated thing starts: "not on the radiator, it's too hot".
_IT_OPENERS = (("it", "s"), ("it", "is"), ("its",), ("e",), ("este",))


def without_its(text: str) -> str:
    """The text without its clauses about "it" (after a negation, the negated thing: "I want
    to sit, but not on the radiator, it's too hot" -> "i want to sit"), unless nothing else is
    left."""
    kept = [c.words for c in clauses(text) if not any(c.words[: len(o)] == o for o in _IT_OPENERS)]
    return ", ".join(" ".join(w) for w in kept if w) or text
