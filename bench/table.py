"""The one summary table `python -m bench` prints at the end: case, sasctl, each baseline, ratio.

Benchmarks `record` a row per case: sasctl's figure and each baseline's, measured in the same
run, each the median over rounds with its min-max (never best-of). The ratio is always "how
many times better sasctl is": baseline / sasctl for times, sasctl / baseline for rates.

Sizes scale with `SASCTL_BENCH_SCALE` (default 0.1: a tenth of the issue's fleet-sized cases,
so `make bench` takes minutes) and rounds with `SASCTL_BENCH_ROUNDS` (default 3).
"""

from __future__ import annotations

import os
import statistics
from collections.abc import Sequence
from dataclasses import dataclass, field


def scale() -> float:
    """The size multiplier for the big cases (1.0 = the issue's sizes)."""
    return float(os.environ.get("SASCTL_BENCH_SCALE", "0.1"))


def rounds(default: int = 3) -> int:
    """How many rounds each contender runs."""
    return max(1, int(os.environ.get("SASCTL_BENCH_ROUNDS", str(default))))


@dataclass(frozen=True, slots=True)
class Stat:
    """Median and range of one contender's rounds."""

    median: float
    lo: float
    hi: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Stat:
        """The median and min-max of some rounds."""
        return cls(statistics.median(values), min(values), max(values), len(values))


@dataclass
class Row:
    """One case: sasctl against its baselines, in one unit."""

    case: str
    unit: str  # "s", "ms", "µs", "rec/s", "MB"
    ours: Stat
    baselines: dict[str, Stat] = field(default_factory=dict)
    higher_is_better: bool = False
    note: str = ""


ROWS: list[Row] = []


def record(row: Row) -> Row:
    """Add a row to the summary (and return it, for the module's own printout)."""
    ROWS.append(row)
    return row


def _fmt(v: float) -> str:
    if v >= 10_000:
        return f"{v:,.0f}"
    if v >= 100:
        return f"{v:.0f}"
    if v >= 10:
        return f"{v:.1f}"
    return f"{v:.2f}" if v >= 1 else f"{v:.3g}"


def cell(s: Stat, unit: str) -> str:
    """`median unit (min-max)`."""
    if s.n == 1:
        return f"{_fmt(s.median)} {unit}"
    return f"{_fmt(s.median)} {unit} ({_fmt(s.lo)}-{_fmt(s.hi)})"


def ratio(row: Row, base: Stat) -> float:
    """How many times better sasctl is than this baseline (> 1: sasctl wins)."""
    a, b = row.ours.median, base.median
    if row.higher_is_better:
        return a / b if b else float("inf")
    return b / a if a else float("inf")


def render(rows: Sequence[Row] = ()) -> str:
    """The summary table as text."""
    rows = rows or ROWS
    lines: list[tuple[str, ...]] = [("case", "sasctl", "baseline", "baseline value", "ratio")]
    for r in rows:
        ours = cell(r.ours, r.unit)
        if not r.baselines:
            lines.append((r.case, ours, "-", r.note or "-", "-"))
        for k, (name, s) in enumerate(r.baselines.items()):
            lines.append(
                (
                    r.case if k == 0 else "",
                    ours if k == 0 else "",
                    name,
                    cell(s, r.unit),
                    f"{ratio(r, s):.2f}x",
                )
            )
    widths = [max(len(line[i]) for line in lines) for i in range(5)]
    out = []
    for i, line in enumerate(lines):
        out.append("  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)).rstrip())
        if i == 0:
            out.append("  ".join("-" * w for w in widths))
    return "\n".join(out)
