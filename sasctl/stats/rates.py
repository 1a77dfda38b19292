"""Every k/n rate the tables report, with its exact (Clopper–Pearson) 95% interval.

A rate such as "28/33 (85%)" says little without its uncertainty: with n = 33 the exact interval
is [0.68, 0.95]. The rates are gathered from the computed tables, not recounted, so each row is
the very number a table prints.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from sasctl.stats.results import Results
from sasctl.stats.tests import clopper_pearson


@dataclass(frozen=True, slots=True)
class RateRow:
    """One rate: what it is, where the tables print it, k of n, and the exact 95% interval."""

    quantity: str
    where: str
    k: int
    n: int
    proportion: float
    low: float
    high: float


CONFIRMATION = "post-arrival visual confirmation"  # where the confirmations come from (no table)


def _counts(res: Results) -> Iterator[tuple[str, str, int, int]]:
    for r in res.fastpath.rows:
        yield f"fast path, {r.population}, {r.session}", "Fast-path rate", r.fast, r.n
    le = res.learning
    if le:
        yield (
            f"L3b picks the dominant node ({le.selection.describe()})",
            "Table 10",
            le.correct,
            le.n,
        )
    tr = res.transfer
    if tr:
        for row in tr.rows:
            name = row.scenario or row.category
            yield f"semantic accuracy, {name}", "Table 11", row.correct, row.n
            yield f"navigation completion, {name}", "Table 11 / Fig. 11", row.nav_success, row.n
    # Schema 2.2: each kind's share of the decisions (the funnel's rows), and its post-arrival
    # confirmation rate over the answers the check gave a verdict on.
    for a in res.answers:
        yield f"{a.kind}, {a.session}", "Inclusion funnel", a.answers, a.n
        yield f"{a.kind} visually confirmed, {a.session}", CONFIRMATION, a.confirmed, a.checked


def rates(res: Results) -> tuple[RateRow, ...]:
    """Each rate of the results with its Clopper–Pearson interval (rows with n = 0 left out)."""
    out = []
    for quantity, where, k, n in _counts(res):
        if n <= 0:
            continue
        cp = clopper_pearson(k, n)
        out.append(RateRow(quantity, where, k, n, cp.proportion, cp.low, cp.high))
    return tuple(out)
