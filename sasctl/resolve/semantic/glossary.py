"""A Romanian instruction glossed into English, so the English model reads it.

all-MiniLM-L6-v2 was trained on English; on Romanian it matches subwords, not meaning ("unde e
cald?", where is it warm, scored as "e prea cald", it is too warm). A word-by-word gloss from a
domain glossary (`data/glossary_ro.yaml`: phrases first, longest first, then words, then a word
without its definite article) turns "mă dor picioarele, vreau un loc unde să stau" into "my feet
hurt i want a place where to stay", which the model places like the English instruction.

The gloss is refused (None) when a word is left that neither the glossary, the map, nor the
model's English vocabulary knows: a guess about an unknown word would be a guess about the place.
"""

from __future__ import annotations

import hashlib
import itertools
import re
from collections.abc import Collection
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import yaml

from sasctl.errors import EnvError, located
from sasctl.resolve.semantic.clauses import CLAUSE_END
from sasctl.text import normalize

GLOSSARY_RO = "glossary_ro.yaml"
# Definite articles and case endings Romanian glues to a noun, tried longest first when the
# word itself is not listed: (ending, what replaces it) — "caloriferul" -> "calorifer",
# "toaletei" -> "toaleta", "scarile" -> "scari".
_ENDINGS = (
    ("ului", ""), ("ilor", ""), ("elor", "e"), ("ul", ""), ("lor", ""), ("le", ""),
    ("ei", "a"), ("ii", "e"), ("ua", "a"), ("a", ""), ("l", ""),
)  # fmt: skip
# What ends a clause, kept in the gloss (a group, so `split` returns it).
_PUNCT = re.compile(f"({CLAUSE_END.pattern})")
_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass(frozen=True, slots=True)
class Glossary:
    """Normalised Romanian phrase (tuple of words) -> English words."""

    entries: dict[tuple[str, ...], str]
    longest: int
    md5: str

    def gloss(self, text: str, known: Collection[str]) -> tuple[str | None, tuple[str, ...]]:
        """(the English gloss, or None when a word is unknown; the unknown words). `known`:
        words that pass through as they are (the map's words, English words)."""
        out: list[str] = []
        unknown: list[str] = []
        # Clause by clause, keeping the punctuation between: the goal clause is read from it.
        for chunk, mark in itertools.zip_longest(*[iter(_PUNCT.split(text))] * 2, fillvalue=""):
            self._gloss(normalize(chunk).split(), known, out, unknown)
            if mark.strip() and out:
                out[-1] += mark.strip()[0]
        gloss = " ".join(w for w in out if w)
        return (None if unknown else gloss), tuple(unknown)

    def _gloss(
        self, words: list[str], known: Collection[str], out: list[str], unknown: list[str]
    ) -> None:
        k = 0
        while k < len(words):
            for n in range(min(self.longest, len(words) - k), 0, -1):
                hit = self.entries.get(tuple(words[k : k + n]))
                if hit is not None:
                    out.append(hit)
                    k += n
                    break
            else:
                w = words[k]
                word = self._word(w)
                if word is None:
                    # An English or map word with a Romanian article ("laptopul"): the word.
                    word = w if w in known else self._base(w, known)
                if word is None:
                    if not any(c.isdigit() for c in w):
                        unknown.append(w)
                    word = w
                out.append(word)
                k += 1

    def knows(self, w: str) -> bool:
        """Whether one word is Romanian the glossary turns into other words (as it is or
        without its article); "radiator" and "wc" gloss to themselves: no sign of Romanian."""
        hit = self.entries.get((w,))
        if hit is None:
            hit = self._word(w)
        return hit is not None and hit != w

    @staticmethod
    def _base(w: str, known: Collection[str]) -> str | None:
        for ending, repl in _ENDINGS:
            if w.endswith(ending) and len(w) - len(ending) >= 3:
                base = w[: -len(ending)] + repl
                if base in known:
                    return base
        return None

    def _word(self, w: str) -> str | None:
        for ending, repl in _ENDINGS:
            if w.endswith(ending) and len(w) - len(ending) >= 3:
                hit = self.entries.get((w[: -len(ending)] + repl,))
                if hit is not None:
                    return hit
        return None


@cache
def glossary_ro() -> Glossary:
    """The bundled Romanian glossary (checked: one-line errors name the file and key)."""
    res = resources.files("sasctl.resolve.semantic") / "data" / GLOSSARY_RO
    blob = res.read_bytes()
    return parse(blob, str(res))


def parse(blob: bytes, where: str) -> Glossary:
    """A glossary from YAML bytes: `phrases:` and `words:` mappings of Romanian to English."""
    doc = yaml.load(blob, Loader=_LOADER) or {}
    if not isinstance(doc, dict) or set(doc) - {"phrases", "words"}:
        raise EnvError(located(where, "expected the mappings phrases: and words:"))
    entries: dict[tuple[str, ...], str] = {}
    for section in ("phrases", "words"):
        raw = doc.get(section) or {}
        if not isinstance(raw, dict):
            raise EnvError(located(where, "expected a mapping", field=section))
        for ro, en in raw.items():
            key = tuple(normalize(str(ro)).split())
            if not key or not isinstance(en, str):
                raise EnvError(located(where, f"{ro!r}: expected text", field=section))
            value = " ".join(normalize(en).split())
            if entries.get(key, value) != value:
                message = f"{ro!r} glossed twice ({entries[key]!r}, {value!r})"
                raise EnvError(located(where, message, field=section))
            entries[key] = value
    return Glossary(entries, max(map(len, entries), default=1), hashlib.md5(blob).hexdigest())


@cache
def english_words() -> frozenset[str]:
    """Whole words of the model's (English, uncased) WordPiece vocabulary."""
    import orjson

    res = resources.files("sasctl.resolve.semantic") / "data" / "tokenizer.json"
    vocab = orjson.loads(res.read_bytes())["model"]["vocab"]
    return frozenset(w for w in vocab if w.isalpha() and w.isascii() and len(w) > 1)
