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
        if len(w) >= 4 and w.isalpha() and w not in english and w not in known:
            close = difflib.get_close_matches(w, spelling, n=1, cutoff=SPELLING_CUTOFF)
            if close:
                w, changed = close[0], True
        out.append(w)
    return " ".join(out) if changed else None


def room_spelled_by_number(
    words: Sequence[str], rooms: Iterable[str], known: Collection[str]
) -> str | None:
    """The words with each bare number that is the number of exactly one of `rooms` written as
    that room, when every unknown code is one; else None. People drop a room's letters; a
    number no room has stays unknown."""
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
