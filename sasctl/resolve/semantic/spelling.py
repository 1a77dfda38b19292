"""Words of an instruction read as the map's: a misspelt word one slip from the map's
vocabulary ("toylet" -> "toilet"), a bare number as the one room that has it ("lab 202" ->
"lab cb202"). The cascade is run again on the text; each returns None when nothing changes."""

from __future__ import annotations

from collections.abc import Collection, Iterable, Sequence

from sasctl.resolve.semantic.words import CODE

# difflib's ratio a misspelt word must reach with a vocabulary word ("toylet"/"toilet" 0.83).
SPELLING_CUTOFF = 0.8


def respelled(words: Sequence[str], known: Collection[str], spelling: Sequence[str]) -> str | None:
    """The words with each misspelt one written as the word of `spelling` (the map's and its
    vocabulary's) it is one slip from ("chiar" -> "chair"), when a word is neither English nor
    `known`; else None."""
    import difflib

    from sasctl.resolve.semantic.glossary import english_words

    english = english_words()
    out, changed = [], False
    for w in words:
        swapped = _swapped_stopword(w) if w not in english and w not in known else None
        if swapped is not None:  # "teh": too short for difflib's ratio, one swap from "the"
            w, changed = swapped, True
        elif len(w) >= 4 and w.isalpha() and w not in english and w not in known:
            close = difflib.get_close_matches(w, spelling, n=1, cutoff=SPELLING_CUTOFF)
            if close:
                w, changed = close[0], True
        out.append(w)
    return " ".join(out) if changed else None


def _swapped_stopword(w: str) -> str | None:
    """The stop word `w` is with two neighbouring letters swapped ("teh", "adn"), if any."""
    from sasctl.text import STOPWORDS

    if len(w) < 3 or not w.isalpha():
        return None
    for k in range(len(w) - 1):
        cand = w[:k] + w[k + 1] + w[k] + w[k + 2 :]
        if cand != w and cand in STOPWORDS:
            return cand
    return None


# A room number said aloud, digit by digit ("two-oh-three"): how people read one out.
_DIGITS = {
    "zero": "0", "oh": "0", "one": "1", "two": "2", "three": "3", "four": "4", "five": "5",
    "six": "6", "seven": "7", "eight": "8", "nine": "9",
    # Romanian ("doi zero patru"): read aloud the same way
    "unu": "1", "doi": "2", "trei": "3", "patru": "4", "cinci": "5", "sase": "6", "sapte": "7",
    "opt": "8", "noua": "9",
}  # fmt: skip


def spoken_digits(words: Sequence[str]) -> list[str]:
    """The words with each run of three or more digit words written as its number ("two oh
    three" -> "203"); "oh" counts only inside a run (a shorter run is a count, not a number)."""
    out: list[str] = []
    k = 0
    while k < len(words):
        j = k
        while j < len(words) and words[j] in _DIGITS and (j > k or words[j] != "oh"):
            j += 1
        if j - k >= 3 and words[j - 1] != "oh":
            out.append("".join(_DIGITS[w] for w in words[k:j]))
            k = j
        else:
            out.append(words[k])
            k += 1
    return out


def room_spelled_by_number(
    words: Sequence[str], rooms: Iterable[str], known: Collection[str]
) -> str | None:
    """The words with each bare number (or one said digit by digit) that is the number of
    exactly one of `rooms` written as that room, when every unknown code is one; else None.
    People drop a room's letters; a number no room has stays unknown."""
    words = spoken_digits(words)
    by_digits: dict[str, set[str]] = {}
    for room in rooms:
        by_digits.setdefault("".join(c for c in room if c.isdigit()), set()).add(room)
    out, changed = [], False
    for w in words:
        if CODE.search(w) and w not in known:
            found = by_digits.get(w, set()) if w.isdigit() else set()
            if len(found) != 1:
                return None
            (w,) = found
            changed = True
        out.append(w)
    return " ".join(out) if changed else None
