"""BERT's uncased WordPiece tokeniser in pure Python, read from a `tokenizer.json`.

The `tokenizers` package does the same in Rust but pulls in `huggingface_hub` and 40 MB of
dependencies; an instruction is a dozen words, so Python is fast enough (tens of µs) and the
result is identical (a test compares the two on the evaluation set).
"""

from __future__ import annotations

import re
import unicodedata
from functools import lru_cache
from pathlib import Path

import orjson

from sasctl.errors import SasctlError, located


def _is_punct(ch: str) -> bool:
    cp = ord(ch)
    # BERT counts every non-alphanumeric ASCII symbol as punctuation, even "$" and "^".
    if 33 <= cp <= 47 or 58 <= cp <= 64 or 91 <= cp <= 96 or 123 <= cp <= 126:
        return True
    return unicodedata.category(ch).startswith("P")


def _is_cjk(cp: int) -> bool:
    return (
        0x4E00 <= cp <= 0x9FFF
        or 0x3400 <= cp <= 0x4DBF
        or 0x20000 <= cp <= 0x2A6DF
        or 0x2A700 <= cp <= 0x2B73F
        or 0x2B740 <= cp <= 0x2B81F
        or 0x2B820 <= cp <= 0x2CEAF
        or 0xF900 <= cp <= 0xFAFF
        or 0x2F800 <= cp <= 0x2FA1F
    )


# ASCII text (most instructions) needs none of the per-character Unicode work below: of its
# controls, tab/newline/return become spaces and the rest go; nothing is CJK or accented. The
# same result, a few times faster (a test checks both paths agree on every evaluation text).
_ASCII_CLEAN = {c: (" " if chr(c) in "\t\n\r" else None) for c in (*range(32), 127)}
# BertPreTokenizer on ASCII: a run of characters that are neither space nor punctuation (the
# ranges of `_is_punct`) is a word, and every punctuation character is one.
_ASCII_WORDS = re.compile(r"[^\s!-/:-@\[-`{-~]+|[!-/:-@\[-`{-~]")


def _normalise(text: str) -> str:
    """BertNormalizer: clean control characters, space out CJK, lowercase, strip accents."""
    if text.isascii():
        return text.translate(_ASCII_CLEAN).lower()
    return _normalise_unicode(text)


def _normalise_unicode(text: str) -> str:
    out: list[str] = []
    for ch in text:
        cp = ord(ch)
        if cp == 0 or cp == 0xFFFD:
            continue
        cat = unicodedata.category(ch)
        if ch in "\t\n\r" or cat == "Zs":
            out.append(" ")
        elif cat.startswith("C"):
            continue
        elif _is_cjk(cp):
            out.append(f" {ch} ")
        else:
            out.append(ch)
    lowered = "".join(out).lower()
    return "".join(
        c for c in unicodedata.normalize("NFD", lowered) if unicodedata.category(c) != "Mn"
    )


def _pre_tokenise(text: str) -> list[str]:
    """BertPreTokenizer: split on whitespace, and every punctuation character is a word."""
    if text.isascii():
        return _ASCII_WORDS.findall(text)
    return _pre_tokenise_unicode(text)


def _pre_tokenise_unicode(text: str) -> list[str]:
    words: list[str] = []
    for chunk in text.split():
        cur = ""
        for ch in chunk:
            if _is_punct(ch):
                if cur:
                    words.append(cur)
                    cur = ""
                words.append(ch)
            else:
                cur += ch
        if cur:
            words.append(cur)
    return words


class WordPiece:
    """Greedy longest-match-first WordPiece over a vocabulary, with [CLS]/[SEP] around it."""

    def __init__(self, vocab: dict[str, int], max_length: int = 128, max_chars: int = 100) -> None:
        self.vocab = vocab
        self.max_length = max_length
        self.max_chars = max_chars
        self.unk = vocab["[UNK]"]
        self.cls = vocab["[CLS]"]
        self.sep = vocab["[SEP]"]

    @classmethod
    def from_file(cls, path: Path) -> WordPiece:
        """Read the vocabulary and limits of a Hugging Face `tokenizer.json` (WordPiece model)."""
        try:
            doc = orjson.loads(path.read_bytes())
            model = doc["model"]
            vocab = model["vocab"]
            if model.get("type") != "WordPiece" or not isinstance(vocab, dict):
                raise KeyError("model.type")
            trunc = doc.get("truncation") or {}
            return cls(
                {str(k): int(v) for k, v in vocab.items()},
                int(trunc.get("max_length", 128)),
                int(model.get("max_input_chars_per_word", 100)),
            )
        except (OSError, orjson.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            raise SasctlError(located(path, f"not a WordPiece tokenizer.json ({exc})")) from None

    def _word(self, word: str) -> list[int]:
        if len(word) > self.max_chars:
            return [self.unk]
        ids: list[int] = []
        start = 0
        while start < len(word):
            end = len(word)
            piece = None
            while start < end:
                sub = word[start:end] if start == 0 else "##" + word[start:end]
                piece = self.vocab.get(sub)
                if piece is not None:
                    break
                end -= 1
            if piece is None:
                return [self.unk]
            ids.append(piece)
            start = end
        return ids

    @lru_cache(maxsize=4096)  # noqa: B019 - one tokeniser per process, kept for its lifetime
    def encode(self, text: str) -> tuple[int, ...]:
        """Token ids of one text: [CLS] pieces [SEP], truncated to `max_length`."""
        return self.ids(_pre_tokenise(_normalise(text)))

    def ids(self, words: list[str]) -> tuple[int, ...]:
        """Token ids of pre-tokenised words: [CLS] pieces [SEP], truncated to `max_length`."""
        ids: list[int] = []
        for w in words:
            ids.extend(self._word(w))
        return (self.cls, *ids[: self.max_length - 2], self.sep)
