"""Step 0's compiled index: every promoted example's tokens, with an inverted index for Jaccard.

Algorithm 1 tokenises and scores every example of every promotion per instruction. Here the
examples are tokenised once, and an inverted index holds, for each example, only its *prefix*:
its rarest |E| - ceil(t|E|) + 1 tokens under one global order (rarest first). If
J(I, E) >= t then |I ∩ E| >= ceil(t|E|), so I must contain one of those prefix tokens: probing
the postings of the instruction's tokens finds every example that can reach t, and only those
are scored. Common words ("take", "place") sit at the end of the order and so are rarely in a
prefix, which keeps the lists short as the digest grows (prefix filtering, Bayardo et al. 2007).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from sasctl.digest.load import PromotionEntry
from sasctl.text import normalize_nocache, tokenize_nocache

_EPS = 1e-9  # t*n is computed in floating point; 0.6*5 must count as 3, not 3.0000000000000004
# Below this many postings, scoring them all is cheaper than ordering the instruction's tokens.
_SHORT = 64


@dataclass(frozen=True, slots=True)
class M3Match:
    """One promoted example scoring at least the index's minimum Jaccard against an instruction."""

    preference_idx: int  # 0-based position in the digest's l3a_promotions_ready
    example_idx: int
    example: str
    node_id: int
    frequency: int
    score: float


def example_tokens(example: str) -> frozenset[str]:
    """Step 0 tokens of a text: normalised (§4.2) then content tokens, for examples and input."""
    # Uncached: a digest's examples are tokenised once, at load, and would only churn the caches.
    return tokenize_nocache(normalize_nocache(example))


def min_overlap(t: float, n: int) -> int:
    """The fewest shared tokens a set of size n needs for Jaccard >= t with anything: ceil(t*n)."""
    return max(0, math.ceil(t * n - _EPS))


def _best_first(si: tuple[float, int]) -> tuple[float, int]:
    return -si[0], si[1]


class PreferenceIndex:
    """Promoted examples, tokenised once, with prefix-filtered postings for Jaccard >= min_score."""

    def __init__(self, promotions: Sequence[tuple[int, PromotionEntry]], min_score: float) -> None:
        """`promotions` pairs each promotion with its 0-based position in the digest's list."""
        self.min_score = min_score
        entries: list[tuple[frozenset[str], int, int, str, int, int]] = []
        for p_idx, p in promotions:
            for e_idx, ex in enumerate(p.examples):
                entries.append((example_tokens(ex), p_idx, e_idx, ex, p.node_id, p.frequency))
        self._tokens = [e[0] for e in entries]
        self._sizes = [len(e[0]) for e in entries]
        self._matches = [M3Match(e[1], e[2], e[3], e[4], e[5], 0.0) for e in entries]
        df = Counter(t for toks in self._tokens for t in toks)
        self._df = dict(df)
        postings: dict[str, list[int]] = {}
        for i, toks in enumerate(self._tokens):
            n = len(toks)
            keep = n - min_overlap(min_score, n) + 1
            for tok in sorted(toks, key=lambda t: (df[t], t))[:keep]:
                postings.setdefault(tok, []).append(i)
        self._postings = {t: tuple(v) for t, v in postings.items()}
        self._full: dict[str, tuple[int, ...]] | None = None  # built on first negation
        self.size = len(entries)

    def entry(self, i: int) -> M3Match:
        """Example i (digest order) with score 0."""
        return self._matches[i]

    def scored(self, tokens: frozenset[str]) -> list[tuple[float, int]]:
        """(Jaccard, example) for every example scoring >= min_score (and > 0), best first."""
        n = len(tokens)
        if not n:
            return []
        t = self.min_score
        if self.size <= _SHORT:
            # A small digest (the FIIR one has 14 examples): scoring every example costs less
            # than gathering postings, and finds the same ones (the rest score below t).
            return self._score(tokens, range(self.size), t)
        get = self._postings.get
        lists = [hit for hit in map(get, tokens) if hit]
        if not lists:
            return []
        if sum(map(len, lists)) > _SHORT:
            # Long lists: probe only the instruction's own prefix (its rarest tokens). Both
            # prefixes are taken under the same order, so a pair reaching t still meets.
            df = self._df
            keep = n - min_overlap(t, n) + 1
            rare = sorted(tokens, key=lambda tok: (df.get(tok, 0), tok))[:keep]
            lists = [hit for hit in map(get, rare) if hit]
            if not lists:
                return []
        cands = lists[0] if len(lists) == 1 else set().union(*lists)
        return self._score(tokens, cands, t)

    def _score(
        self, tokens: frozenset[str], cands: Iterable[int], t: float
    ) -> list[tuple[float, int]]:
        n = len(tokens)
        lo = math.ceil(t * n - _EPS)
        hi = n / t + _EPS if t > 0 else math.inf
        out: list[tuple[float, int]] = []
        sizes, toks = self._sizes, self._tokens
        for i in cands:
            m = sizes[i]
            if lo <= m <= hi:
                inter = len(tokens & toks[i])
                if inter:
                    score = inter / (n + m - inter)
                    if score >= t:
                        out.append((score, i))
        if len(out) > 1:
            out.sort(key=_best_first)
        return out

    def matches(self, tokens: frozenset[str]) -> list[M3Match]:
        """Every example with Jaccard >= min_score (and > 0), best first, then digest order."""
        out = []
        for score, i in self.scored(tokens):
            b = self._matches[i]
            out.append(
                M3Match(b.preference_idx, b.example_idx, b.example, b.node_id, b.frequency, score)
            )
        return out

    def nodes_sharing(self, tokens: frozenset[str], need: float) -> set[int]:
        """Nodes of the examples sharing at least `need` tokens with `tokens` (negation scopes)."""
        if self._full is None:
            full: dict[str, list[int]] = {}
            for i, toks in enumerate(self._tokens):
                for tok in toks:
                    full.setdefault(tok, []).append(i)
            self._full = {t: tuple(v) for t, v in full.items()}
        shared = Counter(i for tok in tokens for i in self._full.get(tok, ()))
        return {self._matches[i].node_id for i, k in shared.items() if k >= need - _EPS}
