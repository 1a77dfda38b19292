"""One call per `sasctl stats` command: read the logs, pick the paper's selection, build the table.

The command line passes its options straight through; `None` keeps the protocol selection of
the scenario file and `all` drops that filter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from sasctl.errors import opt
from sasctl.stats import tables
from sasctl.stats.data import SESSION_PLATFORM, Analysis, Flags, Selection, analyse
from sasctl.stats.data import Sides as Sides  # re-exported: the CLI builds it from its options
from sasctl.stats.discrepancies import Check, discrepancies
from sasctl.stats.results import compute

if TYPE_CHECKING:
    from sasctl.stats.figures import FigureFile, FigureOptions
    from sasctl.stats.rates import RateRow
    from sasctl.stats.report import ReportFiles, TableRenderer
    from sasctl.stats.sensitivity import Sensitivity

# matplotlib (figures, report) and the resolver (sensitivity) are imported by the commands that
# need them, so the table commands start without them.


@dataclass(frozen=True, slots=True)
class Inputs:
    """What every stats command reads: logs, the scenario file, the environment."""

    logs: Sequence[str]
    scenarios: Path | None = None
    env: Path | None = None

    def analysis(self) -> Analysis:
        """Read and classify the logs."""
        return analyse(self.logs, self.scenarios, self.env)


def selection(
    a: Analysis, table: str, options: Flags = SESSION_PLATFORM, **overrides: str | None
) -> Selection:
    """The protocol selection of `table`, with the overrides (set by `options`) applied."""
    return Selection.of(a.scenarios.selection(table), options).override(**overrides)


def funnel(i: Inputs) -> tables.Funnel:
    """`sasctl stats funnel`."""
    return tables.funnel(i.analysis())


def learning(
    i: Inputs, session: str | None, platform: str | None, scenario: str | None
) -> tables.Learning:
    """`sasctl stats learning`."""
    a = i.analysis()
    return tables.learning(
        a, selection(a, "learning", session=session, platform=platform, scenario=scenario)
    )


def transfer(i: Inputs, session: str | None, platform: str | None) -> tables.Transfer:
    """`sasctl stats transfer`."""
    a = i.analysis()
    return tables.transfer(a, selection(a, "transfer", session=session, platform=platform))


def concurrent(i: Inputs, session: str | None) -> tables.Concurrent:
    """`sasctl stats concurrent`."""
    a = i.analysis()
    spec = a.scenarios.selection("concurrent")
    return tables.concurrent(
        a,
        selection(a, "concurrent", (opt("session"), None), session=session),
        spec.get("pair_label_pattern"),
    )


def latency(i: Inputs, sides: Sides = Sides()) -> tables.Latency:
    """`sasctl stats latency`."""
    a = i.analysis()
    return tables.latency(a, *sides.selections(a.scenarios))


def fastpath(i: Inputs) -> tables.FastPath:
    """`sasctl stats fastpath`."""
    return tables.fastpath(i.analysis())


def paper_tests(i: Inputs, sides: Sides = Sides()) -> tables.PaperTests:
    """`sasctl stats tests`."""
    a = i.analysis()
    return tables.paper_tests(a, *sides.selections(a.scenarios))


def checks(i: Inputs, sides: Sides = Sides()) -> tuple[Check, ...]:
    """`sasctl stats discrepancies`."""
    return discrepancies(compute(i.analysis(), sides))


def rates(i: Inputs, sides: Sides = Sides()) -> tuple[RateRow, ...]:
    """`sasctl stats rates`."""
    from sasctl.stats.rates import rates as rate_rows

    return rate_rows(compute(i.analysis(), sides))


def figures(
    i: Inputs, out: Path, sides: Sides = Sides(), opts: FigureOptions | None = None
) -> tuple[FigureFile, ...]:
    """`sasctl stats figures`."""
    from sasctl.stats.figures import FigureOptions, write_figures

    return write_figures(compute(i.analysis(), sides), out, None, opts or FigureOptions())


def sweep(i: Inputs, digests: Path, out: Path | None = None) -> Sensitivity:
    """`sasctl stats sensitivity`: both sweeps; the heat map goes to `out` when given."""
    from sasctl.stats.figures import save, sensitivity_figure
    from sasctl.stats.sensitivity import sensitivity

    s = sensitivity(i.analysis(), digests)
    if out is not None:
        save(sensitivity_figure(s), out, "fig_sensitivity", "Sensitivity sweep")
    return s


def report(
    i: Inputs,
    out: Path,
    tables: TableRenderer,
    digests: Path | None = None,
    sides: Sides = Sides(),
    opts: FigureOptions | None = None,
    html: bool = False,
) -> ReportFiles:
    """`sasctl stats report`: with `digests`, the sensitivity sweep is included."""
    from sasctl.stats.figures import FigureOptions
    from sasctl.stats.report import write_report
    from sasctl.stats.sensitivity import sensitivity

    a = i.analysis()
    sens = sensitivity(a, digests) if digests else None
    return write_report(compute(a, sides), out, tables, sens, opts or FigureOptions(), html)
