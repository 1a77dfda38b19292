"""Text normalisation and tokenisation shared by the resolver (L3a) and the M3 extractor.

Both must agree token for token: an M3 key computed offline is matched online at Step 0.
The token rules reproduce the published `M3_operator_preferences.jsonl` keys: lower case,
diacritics stripped, runs of word characters (so `lab_cb204` stays one token, `du-te` is two),
English and Romanian stop words removed, duplicates dropped.

Each function has an uncached twin (`*_nocache`): the literal baseline resolver in `bench/`
uses those so that its timings are not flattered by the caches the compiled resolver enjoys.
"""

from __future__ import annotations

import re
import unicodedata
from functools import lru_cache

# Words that carry no destination. Kept deliberately small: the authors' keys keep words such as
# "take", "here", "some", "somewhere", "too", "there", "out" and "between", so those are NOT here.
STOPWORDS_EN = frozenset(
    "a an the to go me i my can is it in and for on of where at please you we us our your "
    "be am are was with from by that this".split()
)
STOPWORDS_RO = frozenset(
    "la du de si sa ma mi pe cu din un o al ale ai este e in spre catre".split()
)
STOPWORDS = STOPWORDS_EN | STOPWORDS_RO

_WORD = re.compile(r"\w+")
_SPACE = re.compile(r"\s+")
_PUNCT = re.compile(r"[^\w\s]")


def strip_diacritics(text: str) -> str:
    """Remove combining marks: ă â î ș ş ț ţ become a a i s s t t."""
    if text.isascii():  # NFKD is the identity on ASCII; most instructions take this path
        return text
    decomposed = unicodedata.normalize("NFKD", text)
    return "".join(c for c in decomposed if not unicodedata.combining(c))


def fold_nocache(text: str) -> str:
    """`fold` without the cache."""
    s = strip_diacritics(text).lower()
    # lower() can itself produce combining marks (e.g. U+0130 -> i + U+0307): strip them too.
    return s if s.isascii() else strip_diacritics(s)


# Byte table for ASCII text: "_" and every character that is neither a word character nor
# whitespace (what _PUNCT matches) become a space. bytes.translate + split is about three times
# faster than the two regex passes, and instructions are nearly always ASCII.
_ASCII_TABLE = bytes(
    32 if c == 95 or not (chr(c).isalnum() or chr(c).isspace()) else c for c in range(256)
)


def normalize_regex(text: str) -> str:
    """The reference form of `normalize` (two regex passes), for any text."""
    s = fold_nocache(text).replace("_", " ")
    s = _PUNCT.sub(" ", s)
    return _SPACE.sub(" ", s).strip()


def normalize_nocache(text: str) -> str:
    """`normalize` without the cache."""
    if text.isascii():  # then folding is lower(): NFKD changes nothing
        return " ".join(text.encode().translate(_ASCII_TABLE).decode().lower().split())
    return normalize_regex(text)


def _translated(texts: list[str]) -> bytes | None:
    """The texts joined by newlines, translated by `_ASCII_TABLE` and lowered as one string
    (100,000 node names cost one translate instead of 100,000 calls); None when a text holds
    a newline or any text is not ASCII (then each takes `normalize_nocache`)."""
    joined = "\n".join(texts)
    if not joined.isascii() or joined.count("\n") != len(texts) - 1 or not texts:
        return None
    return joined.encode().translate(_ASCII_TABLE).lower()


def normalize_many(texts: list[str]) -> list[tuple[str, ...]]:
    """The words of `normalize_nocache` of each text; ASCII texts (map labels nearly always
    are) in one pass (splitting a line into words is what joining them with single spaces
    would undo)."""
    flat = _translated(texts)
    if flat is None:
        return [tuple(normalize_nocache(t).split()) for t in texts]
    return list(map(tuple, map(str.split, flat.decode().split("\n"))))


# Whitespace `str.split` splits ASCII text on, but for the space and the newline.
_OTHER_SPACE = bytes(c for c in range(128) if chr(c).isspace() and c not in (10, 32))


def normalize_lines(texts: list[str]) -> list[str]:
    """`normalize_nocache` of each text; ASCII texts in one pass, as `normalize_many`.

    The translated lines are already normalised when no line has two spaces in a row, a
    space at either end, or other whitespace: then no text is split into words (a fleet
    map's labels are indexed by their first word until an instruction holds one).
    """
    flat = _translated(texts)
    if flat is None:
        return list(map(normalize_nocache, texts))
    lines = flat.decode().split("\n")
    if (
        b"  " in flat
        or b" \n" in flat
        or b"\n " in flat
        or flat.startswith(b" ")
        or flat.endswith(b" ")
        or len(flat.translate(None, _OTHER_SPACE)) != len(flat)
    ):
        return [" ".join(line.split()) for line in lines]
    return lines


def tokenize_nocache(text: str) -> frozenset[str]:
    """`tokenize` without the cache."""
    return frozenset(t for t in _WORD.findall(fold_nocache(text)) if t not in STOPWORDS)


@lru_cache(maxsize=4096)
def fold(text: str) -> str:
    """Lower case and strip diacritics; the first stage of every text comparison."""
    return fold_nocache(text)


@lru_cache(maxsize=4096)
def normalize(text: str) -> str:
    """§4.2 normalisation: fold, `_` to space, punctuation to space, whitespace collapsed."""
    return normalize_nocache(text)


def words(text: str) -> list[str]:
    """All word tokens of the folded text, in order, stop words included."""
    return _WORD.findall(fold(text))


@lru_cache(maxsize=4096)
def tokenize(text: str) -> frozenset[str]:
    """Content tokens: word tokens minus English and Romanian stop words."""
    return tokenize_nocache(text)


def instruction_key(text: str) -> list[str]:
    """The M3 instruction key: sorted content tokens."""
    return sorted(tokenize(text))


def jaccard(a: frozenset[str], b: frozenset[str]) -> float:
    """|a ∩ b| / |a ∪ b|; 0 for two empty sets."""
    if not a and not b:
        return 0.0
    return len(a & b) / len(a | b)
