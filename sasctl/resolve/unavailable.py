"""Places an instruction says are unavailable: "the black chair is taken, find me some other
place to sit", "the men's room is out of order", "scaunul e ocupat".

No negation marker says so, yet the place is excluded as surely as "not the chair": the
semantic cascade must never answer it (Algorithm 1 would not be asked: it never reads these
words, and `--cascade paper` is unchanged). A clause holding one of these words names the
unavailable places; pure word tests, the resolver names the nodes.
"""

from __future__ import annotations

from sasctl.text import normalize_nocache

# Words saying a place cannot be used now (EN and RO, without diacritics as `normalize` folds).
UNAVAILABLE = frozenset(
    "taken occupied busy full broken closed locked blocked unavailable flooded dirty "
    "ocupat ocupata ocupate stricat stricata stricate inchis inchisa inchise blocat blocata "
    "plin plina murdar murdara empty gol goala".split()
)
_OUT_OF = ("out", "of", "order")
_USED_UP = ("used", "up")
_EMPTY = frozenset(
    "empty gol goala".split()
)  # "the extinguisher is used up": empty, as good as out of order
# Clause breaks: punctuation (gone after normalising) is replaced by the words that join
# clauses, so "the chair is taken so take me to the radiator" keeps the radiator's clause apart.
_JOINERS = frozenset("so but and then instead therefore deci dar si apoi".split())


def unavailable_clauses(text: str) -> list[list[str]]:
    """The words of each clause of `text` that says something in it is unavailable."""
    out: list[list[str]] = []
    for part in text.replace(";", ",").replace(".", ",").replace("!", ",").split(","):
        clause: list[str] = []
        for w in [*normalize_nocache(part).split(), "and"]:
            if w not in _JOINERS:
                clause.append(w)
                continue
            joined = " ".join(clause)
            if not UNAVAILABLE.isdisjoint(clause) or any(
                " ".join(p) in joined for p in (_OUT_OF, _USED_UP)
            ):
                out.append(clause)
            clause = []
    return out


def what_ran_out(clause: list[str]) -> list[str] | None:
    """What a clause says has run out, without the words saying so ("the red cylinder on the
    wall is empty": the red cylinder on the wall), for reading it by meaning; None when it
    says no such thing. Only emptiness: "broken", "full", "closed" are as often said of the
    speaker or of what is near the place ("my hands are full of oil", "e aer inchis")."""
    joined = " ".join(clause)
    if _EMPTY.isdisjoint(clause) and " ".join(_USED_UP) not in joined:
        return None
    drop = UNAVAILABLE | set(_OUT_OF) | set(_USED_UP)
    return [w for w in clause if w not in drop]
