"""Every table of the paper computed once on one Analysis (what the report and the checks use)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

from sasctl.errors import UsageError, opt
from sasctl.stats import tables
from sasctl.stats.data import Analysis, Flags, Selection, Sides

T = TypeVar("T")


@dataclass(frozen=True)
class Results:
    """The tables; a table whose selection is empty in these logs is None, with the reason."""

    analysis: Analysis
    learn: Selection
    xfer: Selection
    funnel: tables.Funnel
    fastpath: tables.FastPath
    learning: tables.Learning | None
    transfer: tables.Transfer | None
    concurrent: tables.Concurrent | None
    latency: tables.Latency | None
    tests: tables.PaperTests | None
    missing: dict[str, str] = field(default_factory=dict)
    sides: Sides = field(default_factory=Sides)  # the CLI overrides learn and xfer came from
    answers: tuple[tables.AnswerRow, ...] = ()  # how answers were found (schema 2.2 logs only)


# The report has no --session of its own: an empty concurrent selection points to the command
# that has one.
CONCURRENT_FLAGS: Flags = (f"`sasctl stats concurrent {opt('session')}`", None)


def compute(a: Analysis, sides: Sides = Sides()) -> Results:
    """Compute every table on the scenario file's protocol selections, `sides` overriding."""
    learn, xfer = sides.selections(a.scenarios)
    conc = a.scenarios.selection("concurrent")
    missing: dict[str, str] = {}

    def attempt(name: str, fn: Callable[[], T]) -> T | None:
        try:
            return fn()
        except UsageError as exc:
            missing[name] = str(exc)
            return None

    funnel = tables.funnel(a)
    return Results(
        a,
        learn,
        xfer,
        funnel,
        tables.fastpath(a),
        attempt("learning", lambda: tables.learning(a, learn)),
        attempt("transfer", lambda: tables.transfer(a, xfer)),
        attempt(
            "concurrent",
            lambda: tables.concurrent(
                a, Selection.of(conc, CONCURRENT_FLAGS), conc.get("pair_label_pattern")
            ),
        ),
        attempt("latency", lambda: tables.latency(a, learn, xfer)),
        attempt("tests", lambda: tables.paper_tests(a, learn, xfer)),
        missing,
        sides,
        tables.answers(a, funnel),
    )
