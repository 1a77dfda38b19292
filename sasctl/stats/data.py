"""The classified decision plan every stats table starts from, and the selections that cut it.

The decisions are a lazy polars plan, never one collected frame: for JSONL logs the frame the
reader built (`frame.lazy()`), for an exported dataset a parquet scan, so `stats` on 10^8
decisions holds aggregates and the samples a statistic needs, not the decisions. The helpers
below are the only ways the tables read it: counts and group-bys (streaming aggregates), one
column of a selection in log order (a sample: 8 bytes a value), the first or last rows in log
order (bounded listings).
"""

from __future__ import annotations

from array import array
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

import polars as pl

from sasctl.audit import AuditScan, scan_logs
from sasctl.env import Environment, default_env, load_env
from sasctl.errors import EmptySelection, UsageError, opt
from sasctl.extract.frame import collect_one
from sasctl.stats.scenarios import ScenarioSet, classify, load_scenarios

ALL = "all"
# The options (by parameter name, see errors.opt) that set a selection's session and platform,
# named in the error a command prints when its selection is empty (so the message never names
# options the command lacks); the CLI spells them.
Flags = tuple[str, str | None]
SESSION_PLATFORM: Flags = (opt("session"), opt("platform"))
L3B_FLAGS: Flags = (opt("l3b_session"), opt("l3b_platform"))
L3A_FLAGS: Flags = (opt("l3a_session"), opt("l3a_platform"))


# Log order: what "in log order", "first seen" and a listing's order mean (a JSONL frame is
# read in this order; a dataset's scan has no order of its own).
LOG_ORDER = ["file", "line"]
F = TypeVar("F", pl.DataFrame, pl.LazyFrame)
# Log order as one string (file, a NUL, the zero-padded line): its min is the first record of a
# group in log order, a streaming aggregate where sorting inside the group-by is not.
LOG_KEY = pl.concat_str(
    pl.col("file"), pl.lit("\x00"), pl.col("line").cast(pl.String).str.zfill(12)
)


def count(plan: pl.LazyFrame) -> int:
    """Rows of a plan (a streaming count)."""
    return int(collect_one(plan.select(pl.len())).item())


def aggregate(plan: pl.LazyFrame, **exprs: pl.Expr) -> dict[str, Any]:
    """One row of aggregates of a plan, by name (one streaming pass)."""
    return collect_one(plan.select(**exprs)).row(0, named=True)


def in_log_order(plan: pl.LazyFrame, *columns: str, last: int | None = None) -> pl.DataFrame:
    """`columns` of the plan's rows in log order (all, or only the `last` ones: a top-k)."""
    cols = list(dict.fromkeys([*LOG_ORDER, *columns]))
    if last is None:
        return ordered(plan, *cols)
    tail = plan.select(cols).sort(LOG_ORDER, descending=True, nulls_last=True).head(last)
    return collect_one(tail).reverse()


# A line number's bits in the sort key (a log has fewer than 2^32 lines; the file's rank
# takes the high bits).
_LINE_BITS = 32


def ordered(
    plan: pl.LazyFrame, *columns: str, by: str | None = None, categorical: bool = False
) -> pl.DataFrame:
    """All rows' `columns` in log order, sorted by one 8-byte key, not by (file, line).

    Collected, then sorted in memory: the streaming engine's sort of 2.5M rows peaked at
    +0.9 GB. The file is collected as a categorical (4 bytes a row) and the order is a
    UInt64 key: the file's rank among the distinct files (as strings sort) in the high bits,
    the line in the low. Sorting on (file, line) itself held ~200 bytes a row (the strings
    row-encoded for a multi-column sort) where the values kept are 8. `by`: a column sorted on
    first, log order breaking its ties (time order: `by="timestamp"`). `categorical`: the file
    column is returned as the categorical it was collected as (4 bytes a row, not the names).
    """
    keyed = list(dict.fromkeys(c for c in (*columns, *([by] if by else [])) if c not in LOG_ORDER))
    rows = collect_one(
        plan.select(pl.col("file").cast(pl.Categorical).alias("_file"), pl.col("line"), *keyed)
    )
    files = (
        rows.select(pl.col("_file").unique().drop_nulls())
        .with_columns(name=pl.col("_file").cast(pl.String), code=pl.col("_file").to_physical())
        .sort("name")
    )
    rank = (
        rows["_file"]
        .to_physical()
        .replace_strict(files["code"], pl.arange(0, files.height, eager=True), default=None)
        .cast(pl.UInt64)
        .fill_null(files.height)  # nulls last, as the (file, line) sort had them
    )
    line = rows["line"].cast(pl.UInt64).fill_null((1 << _LINE_BITS) - 1)
    key = rank * (1 << _LINE_BITS) + line
    if by is None:
        order = key.arg_sort()
    else:
        both = pl.DataFrame({"by": rows[by], "key": key})
        order = both.select(pl.arg_sort_by("by", "key", nulls_last=True)).to_series()
    file = pl.col("_file") if categorical else pl.col("_file").cast(pl.String)
    wanted = [file.alias("file") if c == "file" else pl.col(c) for c in columns]
    out = rows.select(wanted)
    return out[order]


def first_in_log_order(plan: pl.LazyFrame, n: int, *columns: str) -> pl.DataFrame:
    """The first `n` rows in log order (a top-k: memory is `n` rows)."""
    cols = list(dict.fromkeys([*LOG_ORDER, *columns]))
    return collect_one(plan.select(cols).sort(LOG_ORDER, nulls_last=True).head(n))


def listing(plan: pl.LazyFrame, k: int, *columns: str) -> tuple[int, pl.DataFrame, pl.DataFrame]:
    """(count, first rows, last rows) of a plan in log order: all rows up to 2 x `k`, else the
    first and the last `k` (top-k queries: memory is 2 x `k` rows, not the plan's)."""
    n = count(plan)
    if n <= 2 * k:
        return n, in_log_order(plan, *columns), pl.DataFrame()
    return n, first_in_log_order(plan, k, *columns), in_log_order(plan, *columns, last=k)


def sample(plan: pl.LazyFrame, column: str) -> array[float]:
    """The non-null values of one column in log order: what a test or a mean needs whole.

    In log order, because a float sum (numpy's mean and SD) depends on the order it adds in,
    and the logs' order is the one every earlier result was computed in. Held: 8 bytes a value
    (an `array` of doubles, a Sequence numpy reads without copying value by value; the file
    and line only while sorting).
    """
    rows = ordered(plan.filter(pl.col(column).is_not_null()), column)
    values = array("d")
    values.frombytes(rows[column].cast(pl.Float64).to_numpy().tobytes())
    return values


@dataclass(frozen=True)
class Analysis:
    """Decisions (a lazy plan with scenario columns), startups, the scenario set, the env."""

    files: Sequence[Path]
    decisions: pl.LazyFrame
    startups: pl.DataFrame
    scenarios: ScenarioSet
    env: Environment
    issues: tuple[str, ...] = field(default=())
    # Decisions per (session group, platform): counted once, the denominators' vocabulary.
    pairs: pl.DataFrame = field(default_factory=lambda: pl.DataFrame())
    # What `decisions` scans: logs over SPILL_BYTES are temporary parquet parts that live as
    # long as their AuditScan, so the analysis holds it (every table queries the plan later).
    source: AuditScan | None = field(default=None, compare=False, repr=False)

    @property
    def height(self) -> int:
        """Decisions read."""
        return int(self.pairs["len"].sum()) if self.pairs.height else 0

    @property
    def sessions(self) -> tuple[str, ...]:
        """The session groups present, sorted."""
        return tuple(sorted(self.pairs["session_group"].unique().drop_nulls().to_list()))

    @property
    def platforms(self) -> tuple[str, ...]:
        """The platforms present, sorted."""
        return tuple(sorted(self.pairs["platform_id"].unique().drop_nulls().to_list()))

    def target_label(self, node_id: int | None) -> str:
        """`9 (radiator_main)`: the node and the first POI it hosts (else the node's name)."""
        if node_id is None:
            return ""
        for p in self.env.pois:
            if p.nearest_node_id == node_id:
                return f"{node_id} ({p.obj_id})"
        node = self.env.nodes.get(node_id)
        return f"{node_id} ({node.name})" if node else str(node_id)


# The decision columns stats reads (besides the reader's context columns): the tables, tests,
# figures and checks, the resolver inputs of the sensitivity sweep (`replay.inputs`) and what
# its M3 re-extraction reads (`extract.m3`: instruction, method, node, allowed, time). The
# reader parses only these: a fleet's logs carry kilobytes of scene text, identified objects
# and checks per decision that no statistic looks at (M2's and M1's columns are not here).
COLUMNS = frozenset(
    {
        "allowed",
        "confirmation_method",
        "confirmed",
        "instruction",
        "nav_outcome",
        "node_id",
        "perception_admitted",
        "platform_id",
        "resolution_method",
        "resolve_ms",
        "semantic_rewrite_rules",
        "start_x",
        "start_y",
        "start_yaw",
        "timestamp",
        "vlm_ms",
        "xy_error_m",
    }
)


def analyse(
    paths: Iterable[str | Path],
    scenarios_path: Path | None = None,
    env_dir: Path | None = None,
) -> Analysis:
    """Read the audit logs once and classify every decision against the scenario patterns.

    An exported dataset stays a scan (`audit.scan_logs`); logs are read into a frame, classified
    once and handed on as `frame.lazy()`, so the tables run the same plans on both.
    """
    log = scan_logs(paths, COLUMNS)
    scenarios = load_scenarios(scenarios_path)
    env = default_env() if env_dir is None else load_env(env_dir)
    plan = classify(log.decisions.drop("date"), scenarios, env)
    if log.in_memory is not None:  # logs: classify once, not in every query
        plan = collect_one(plan).lazy()
    pairs = collect_one(plan.group_by("session_group", "platform_id").len())
    if pairs.height == 0:
        raise UsageError(
            "no decision records in the given audit logs "
            f"({len(log.files)} files read); point sasctl stats at audit JSONL files"
        )
    issues = tuple(f"{i.file}:{i.line}: {i.message}" for i in log.issues)
    return Analysis(log.files, plan, log.startups, scenarios, env, issues, pairs, log)


@dataclass(frozen=True, slots=True)
class Selection:
    """Which decisions a table uses: session group, platform, scenario, method (None = any)."""

    session: str | None = None
    platform: str | None = None
    scenario: str | None = None
    method: str | None = None
    subset: bool = False  # True: only decisions classified into a scenario
    options: Flags = field(default=SESSION_PLATFORM, compare=False)  # who sets it

    @classmethod
    def of(cls, spec: dict[str, str], options: Flags = SESSION_PLATFORM) -> Selection:
        """A selection from a protocol entry of the scenario file, set by `options`."""
        return cls(
            spec.get("session"),
            spec.get("platform"),
            spec.get("scenario"),
            spec.get("method"),
            options=options,
        )

    def override(self, **changes: str | None) -> Selection:
        """Replace fields given on the command line; `all` clears one, None keeps it."""
        kept = {k: (None if v == ALL else v) for k, v in changes.items() if v is not None}
        return replace(self, **kept)  # type: ignore[arg-type]

    def apply(self, frame: F) -> F:
        """The rows of `frame` this selection keeps."""
        return frame.filter(self.where())

    def where(self) -> pl.Expr:
        """The selection as a filter expression."""
        cond = pl.lit(True)
        for col, value in (
            ("session_group", self.session),
            ("platform_id", self.platform),
            ("scenario", self.scenario),
            ("resolution_method", self.method),
        ):
            if value is not None:
                cond = cond & (pl.col(col) == value)
        if self.subset:
            cond = cond & pl.col("scenario").is_not_null()
        return cond

    def describe(self) -> str:
        """`session_b, xplorer-b, scenario subset`: the denominator in words."""
        parts = [
            self.session or "all sessions",
            self.platform or "all platforms",
        ]
        if self.scenario:
            parts.append(f"scenario {self.scenario}")
        elif self.subset:
            parts.append("scenario subset")
        if self.method:
            parts.append(self.method)
        return ", ".join(parts)


def pick(a: Analysis, sel: Selection, what: str) -> tuple[pl.LazyFrame, int]:
    """Apply a selection: (its plan, its count); empty, a UsageError saying what the logs hold."""
    rows = sel.apply(a.decisions)
    n = count(rows)
    if n:
        return rows, n
    session_flag, platform_flag = sel.options
    choose = f"{session_flag}/{platform_flag}" if platform_flag else session_flag
    raise EmptySelection(
        f"{what}: no decisions match ({sel.describe()}); the logs hold sessions "
        f"{', '.join(a.sessions)} and platforms {', '.join(a.platforms)} "
        f"({_pairs(a.pairs)}); choose with {choose} (or `all`){_hint(a, sel)}"
    )


def _pairs(per: pl.DataFrame) -> str:
    """`c_logs/xplorer-c: 7, b_logs/xplorer-b: 2`: decisions per session and platform."""
    per = per.sort("session_group", "platform_id")
    return ", ".join(f"{s}/{p}: {n}" for s, p, n in per.iter_rows())


def _hint(a: Analysis, sel: Selection) -> str:
    """Name the session to pass when only the session filter fails and one session fits.

    Only a suggestion: picking that session silently could mix up robots or runs the user
    did not mean, so the command still fails until the option is given.
    """
    if sel.session is None:
        return ""
    found = replace(sel, session=None).apply(a.decisions).select(pl.col("session_group").unique())
    fits = collect_one(found)["session_group"].drop_nulls()
    if fits.len() != 1:
        return ""
    return f"; these logs fit only with {sel.options[0]} {fits[0]}"


@dataclass(frozen=True, slots=True)
class Sides:
    """Command-line overrides of the two selections the L3b-versus-L3a commands compare.

    The L3b side starts from the scenario file's `learning` protocol entry, the L3a side from
    its `transfer` entry; None keeps the protocol value and `all` drops that filter. This is
    what lets `latency`, `tests` and the report run on logs outside `session_*` folders.
    """

    l3b_session: str | None = None
    l3b_platform: str | None = None
    l3a_session: str | None = None
    l3a_platform: str | None = None

    def selections(self, scenarios: ScenarioSet) -> tuple[Selection, Selection]:
        """The L3b (learning) and L3a (transfer) selections with these overrides applied."""
        learn = Selection.of(scenarios.selection("learning"), L3B_FLAGS)
        xfer = Selection.of(scenarios.selection("transfer"), L3A_FLAGS)
        return (
            learn.override(session=self.l3b_session, platform=self.l3b_platform),
            xfer.override(session=self.l3a_session, platform=self.l3a_platform),
        )
