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
from collections.abc import Sequence
from dataclasses import dataclass

from sasctl.digest.load import PromotionEntry
from sasctl.navigate.text import normalize, tokenize

_EPS = 1e-9  # t*n is computed in floating point; 0.6*5 must count as 3, not 3.0000000000000004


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
    return tokenize(normalize(example))


def min_overlap(t: float, n: int) -> int:
    """The fewest shared tokens a set of size n needs for Jaccard >= t with anything: ceil(t*n)."""
    return max(0, math.ceil(t * n - _EPS))


class PreferenceIndex:
    """Promoted examples, tokenised once, with prefix-filtered postings for Jaccard >= min_score."""

    def __init__(self, promotions: Sequence[PromotionEntry], min_score: float) -> None:
        self.min_score = min_score
        entries: list[tuple[frozenset[str], int, int, str, int, int]] = []
        for p_idx, p in enumerate(promotions):
            for e_idx, ex in enumerate(p.examples):
                entries.append((example_tokens(ex), p_idx, e_idx, ex, p.node_id, p.frequency))
        self._tokens = [e[0] for e in entries]
        self._sizes = [len(e[0]) for e in entries]
        self._matches = [M3Match(e[1], e[2], e[3], e[4], e[5], 0.0) for e in entries]
        df = Counter(t for toks in self._tokens for t in toks)
        postings: dict[str, list[int]] = {}
        for i, toks in enumerate(self._tokens):
            n = len(toks)
            keep = n - min_overlap(min_score, n) + 1
            for tok in sorted(toks, key=lambda t: (df[t], t))[: max(1, keep)]:
                postings.setdefault(tok, []).append(i)
        self._postings = {t: tuple(v) for t, v in postings.items()}
        self._full: dict[str, tuple[int, ...]] | None = None  # built on first negation
        self.size = len(entries)

    def matches(self, tokens: frozenset[str]) -> list[M3Match]:
        """Every example with Jaccard >= min_score (and > 0), best first, then digest order."""
        n = len(tokens)
        if not n or not self.size:
            return []
        postings = self._postings
        cands: set[int] = set()
        for tok in tokens:
            hit = postings.get(tok)
            if hit is not None:
                cands.update(hit)
        if not cands:
            return []
        t = self.min_score
        lo = min_overlap(t, n)
        hi = n / t if t > 0 else math.inf
        out: list[M3Match] = []
        sizes, toks = self._sizes, self._tokens
        for i in cands:
            m = sizes[i]
            if m < lo or m > hi + _EPS:
                continue
            inter = len(tokens & toks[i])
            if not inter:
                continue
            score = inter / (n + m - inter)
            if score >= t:
                base = self._matches[i]
                out.append(
                    M3Match(
                        base.preference_idx,
                        base.example_idx,
                        base.example,
                        base.node_id,
                        base.frequency,
                        score,
                    )
                )
        out.sort(key=lambda x: (-x.score, x.preference_idx, x.example_idx))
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
