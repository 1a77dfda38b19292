"""The digest's size rule (§5.3), shared by compiling and loading a digest.

Its own module so that loading a digest (on every `sasctl resolve --digest`) does not import
the extractors that compiling needs.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

BUDGET_CHARS = 2000  # the paper's ~500 tokens
TRIMMED = (3, 2)  # entities, patterns: the paper's first trim


def trim_to_budget(
    doc: dict[str, Any],
    budget: int,
    size: Callable[[dict[str, Any]], int],
    promotions_too: bool = False,
) -> tuple[dict[str, Any], int]:
    """The digest's size rule (§5.3) on a document, measured by `size`.

    Over budget, entities are trimmed to 3 and patterns to 2, then one fewer of each until
    none. Compiling stops there: promotions are never trimmed. `promotions_too` is for a
    digest read over the loader's budget (a fleet's 10,000 promotions): then the least
    frequent promotions go too, the most frequent kept (ties: the earlier), in file order.
    Returns the document and the number of promotions trimmed; the document may still be
    over budget when what is left alone is.
    """
    ents, pats = doc.get("top_entities"), doc.get("top_patterns")
    ents = ents if isinstance(ents, list) else []
    pats = pats if isinstance(pats, list) else []
    steps = [(len(ents), len(pats)), TRIMMED]
    e, p = TRIMMED
    while e or p:
        e, p = max(e - 1, 0), max(p - 1, 0)
        steps.append((e, p))
    for n_ent, n_pat in steps:
        cut = {**doc, "top_entities": ents[:n_ent], "top_patterns": pats[:n_pat]}
        if size(cut) <= budget:
            return cut, 0
    promoted = cut.get("l3a_promotions_ready")
    if not promotions_too or not isinstance(promoted, list) or not promoted:
        return cut, 0
    order = sorted(range(len(promoted)), key=lambda i: (-_frequency(promoted[i]), i))

    def keeping(k: int) -> dict[str, Any]:
        return {**cut, "l3a_promotions_ready": [promoted[i] for i in sorted(order[:k])]}

    # The size grows with every promotion kept: the largest count that fits, by bisection.
    lo, hi = 0, len(promoted)  # keeping(lo) is the answer when nothing more fits
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if size(keeping(mid)) <= budget:
            lo = mid
        else:
            hi = mid - 1
    return keeping(lo), len(promoted) - lo


def _frequency(item: Any) -> int:
    freq = item.get("frequency") if isinstance(item, dict) else None
    return freq if isinstance(freq, int) and not isinstance(freq, bool) else 0
