"""The paper's tables computed from the classified decision frame, each a frozen result.

Every table carries the Selection it was computed on, so the denominator is always named.
"""

from __future__ import annotations

import re
from array import array
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import polars as pl

from sasctl.audit.record import Method, Outcome
from sasctl.env import Promotion as Criteria
from sasctl.extract.frame import collect_one
from sasctl.resolve.types import REWRITE_RULES
from sasctl.stats.data import (
    Analysis,
    Selection,
    aggregate,
    first_in_log_order,
    in_log_order,
    ordered,
    pick,
    sample,
)
from sasctl.stats.scenarios import fast_path_expr
from sasctl.stats.tests import (
    SHAPIRO_P_MAX_N,
    ClopperPearson,
    CohenD,
    Describe,
    FisherExact,
    InsufficientData,
    MannWhitney,
    RankBiserial,
    ShapiroWilk,
    clopper_pearson,
    cohen_d,
    describe,
    fisher_exact,
    mann_whitney,
    mann_whitney_exact,
    rank_biserial,
    shapiro_wilk,
)

M3 = Method.M3_PREFERENCE.value
DET = Method.DETERMINISTIC.value
SEM = Method.SEMANTIC.value
L3B = Method.L3B_VLM.value
ESCALATED = Method.ESCALATED.value
COMPLETE = Outcome.MISSION_COMPLETE.value


# Counted in a group-by or an aggregate (a null outcome or correctness counts as no).
COMPLETE_N = (pl.col("nav_outcome") == COMPLETE).sum()
CORRECT_N = pl.col("correct").fill_null(False).sum()

# Table 10 lists every decision up to 2 x LISTED; beyond, the first and the last LISTED, and
# says how many are not listed (a fleet's learning selection can hold millions).
LISTED = 100
MAX_BARS = 200  # Fig. 8: more decisions than this are binned by decision index


def _dominant(plan: pl.LazyFrame, counts: pl.DataFrame, column: str) -> tuple[object, int]:
    """Most frequent value of `column` (from `counts`: its values with `n`) and its count; ties
    go to the value seen first in log order (a top-1 query over the tied values only)."""
    per = counts.group_by(column).agg(pl.col("n").sum())
    best = int(per["n"].max())  # type: ignore[arg-type]
    tied = per.filter(pl.col("n") == best)[column].to_list()
    if len(tied) == 1:
        return tied[0], best
    named = [v for v in tied if v is not None]
    cond = pl.col(column).is_in(named)
    if len(named) < len(tied):
        cond = cond | pl.col(column).is_null()
    first = first_in_log_order(plan.filter(cond), 1, column)
    return first[column][0], best


def _counts(plan: pl.LazyFrame, *keys: str) -> pl.DataFrame:
    """Decisions, correct ones and completed ones per distinct `keys` (one streaming group-by)."""
    return collect_one(plan.group_by(keys).agg(n=pl.len(), correct=CORRECT_N, complete=COMPLETE_N))


# ---------------------------------------------------------------- funnel (docs/ac_inclusion_funnel)


@dataclass(frozen=True, slots=True)
class FunnelRow:
    """One funnel line: a count per session group and the total."""

    row_type: str
    label: str
    counts: tuple[int, ...]
    total: int


@dataclass(frozen=True, slots=True)
class Funnel:
    """Inclusion funnel: logged decisions → scenario-classified (per scenario) → outside."""

    sessions: tuple[str, ...]
    rows: tuple[FunnelRow, ...]


INSIDE = pl.col("scenario").is_not_null()
# An outside decision's funnel row: its instruction (null for the classified and the unsaid).
OUTSIDE_LABEL = pl.when(pl.col("scenario").is_null()).then(pl.col("instruction"))


# How an answer was found (schema 2.2): by the semantic step, or by Algorithm 1's own steps only
# after the semantic cascade rewrote the instruction (`extra.semantic_rewrite`). Each is its own
# funnel row, with one row per rewrite rule; logs holding neither get none of these rows.
RULES = pl.col("semantic_rewrite_rules")
SEMANTIC_ANSWER = pl.col("resolution_method") == SEM
REWRITE_ASSISTED = RULES.is_not_null() & pl.col("resolution_method").is_in([DET, M3])
# The rules of a decision as one group-by key (rule names are single words).
_RULES_KEY = RULES.list.join(" ")


def rule_applied(rule: str) -> pl.Expr:
    """The rewrite-assisted answers one rewrite rule took part in."""
    return REWRITE_ASSISTED & RULES.list.contains(rule)


def funnel_counts(a: Analysis) -> pl.DataFrame:
    """Decisions per (scenario, outside instruction, session group, method, rewrite rules): the
    funnel's one group-by."""
    return collect_one(
        a.decisions.group_by(
            "scenario",
            OUTSIDE_LABEL.alias("outside"),
            "session_group",
            "resolution_method",
            _RULES_KEY.alias("rules"),
        ).agg(n=pl.len())
    )


def _answer_groups(counts: pl.DataFrame) -> list[tuple[str, str, pl.Expr]]:
    """The funnel rows of how answers were found, for the kinds these logs hold."""
    keyed = counts.with_columns(semantic_rewrite_rules=pl.col("rules").str.split(" "))
    groups: list[tuple[str, str, pl.Expr]] = []
    if keyed.filter(SEMANTIC_ANSWER.fill_null(False)).height:
        groups.append(("semantic_step", f"answered by the semantic step ({SEM})", SEMANTIC_ANSWER))
    rewritten = keyed.filter(REWRITE_ASSISTED.fill_null(False))
    if rewritten.height:
        groups.append(("semantic_rewrite", REWRITE_LABEL, REWRITE_ASSISTED))
        used = set(rewritten["semantic_rewrite_rules"].explode().drop_nulls().to_list())
        order = [r for r in REWRITE_RULES if r in used] + sorted(used - set(REWRITE_RULES))
        groups += [("semantic_rewrite_rule", f"rewrite rule {r}", rule_applied(r)) for r in order]
    return groups


# (Short enough for the HTML page's record-list titles, which keep 80 characters of a row.)
REWRITE_LABEL = "answered by Steps 0-6 after a semantic-cascade rewrite"


def funnel_groups(a: Analysis, counts: pl.DataFrame) -> list[tuple[str, str, pl.Expr]]:
    """(row_type, label, the row's decisions as a filter) of every funnel line, in the published
    order; `counts` is `funnel_counts(a)`, which says which rows occur and how large they are."""
    labels = a.scenarios.funnel_labels
    logged = labels.get("logged_decisions", "all decision records").format(files=len(a.files))
    groups: list[tuple[str, str, pl.Expr]] = [("logged_decisions", logged, pl.lit(True))]
    # Scenario rows in id order, as the authors' CSV lists them; only scenarios that occur.
    for sid in sorted(counts["scenario"].drop_nulls().unique().to_list()):
        groups.append(("scenario_classified", str(sid), pl.col("scenario") == sid))
    groups.append(("scenario_subtotal", labels.get("scenario_subtotal", "classified"), INSIDE))
    said = counts.filter(pl.col("outside").is_not_null()).group_by("outside").agg(pl.col("n").sum())
    out = sorted(said.iter_rows(), key=lambda g: (-g[1], str(g[0])))
    groups += [("outside_scenario_subset", str(ins), OUTSIDE_LABEL.eq(ins)) for ins, _ in out]
    groups.append(("outside_subtotal", labels.get("outside_subtotal", "not classified"), ~INSIDE))
    return groups + _answer_groups(counts)


def funnel(a: Analysis) -> Funnel:
    """The inclusion funnel of the dataset's docs/ac_inclusion_funnel.csv, from the logs."""
    sessions = a.sessions
    # The row filters read `scenario`, the outside label's `instruction`, the method and the
    # rewrite rules: `counts` has them all.
    counts = funnel_counts(a).with_columns(
        instruction=pl.col("outside"), semantic_rewrite_rules=pl.col("rules").str.split(" ")
    )

    def row(row_type: str, label: str, where: pl.Expr) -> FunnelRow:
        per = counts.filter(where.fill_null(False)).group_by("session_group").agg(pl.col("n").sum())
        got = dict(zip(per["session_group"], per["n"], strict=True))
        vals = tuple(int(got.get(s, 0)) for s in sessions)
        return FunnelRow(row_type, label, vals, sum(vals))

    return Funnel(sessions, tuple(row(*g) for g in funnel_groups(a, counts)))


# ---------------------------------------------------------------- learning (Table 10)


@dataclass(frozen=True, slots=True)
class LearningRow:
    """One decision of the learning cycle."""

    decision: int
    file: str
    line: int
    navigator_version: str | None
    node_id: int | None
    target: str
    correct: bool
    vlm_ms: float | None
    nav_outcome: str | None


@dataclass(frozen=True, slots=True)
class Promotion:
    """Whether the §5.2 criteria hold on the selected decisions alone."""

    frequency: int
    consistency: float
    l3b: int
    min_frequency: int
    min_consistency: float
    min_l3b: int

    @property
    def promoted(self) -> bool:
        """All three criteria met (the extractor's own rule, `env.Promotion.admits`)."""
        criteria = Criteria(self.min_frequency, self.min_consistency, self.min_l3b)
        return criteria.admits(self.frequency, self.consistency, self.l3b)


@dataclass(frozen=True, slots=True)
class LearningBin:
    """Fig. 8 above MAX_BARS decisions: consecutive decisions `first`..`last` (1-based)."""

    first: int
    last: int
    vlm_s: float  # their mean VLM time, seconds (a null time counts as 0, as the bars draw it)
    share: float  # the share of them that was correct
    consistency: float  # the running consistency to the dominant node after `last`


@dataclass(frozen=True, slots=True)
class Learning:
    """Table 10: per decision of one instruction on one platform, with the summary.

    `rows` lists every decision up to 2 x LISTED, else the first and last LISTED (`n` counts
    them all); `bins` is Fig. 8's binned series when there are more than MAX_BARS.
    """

    selection: Selection
    instruction: str
    rows: tuple[LearningRow, ...]
    correct: int
    vlm_ms: Describe
    dominant_node: int | None
    consistency: float
    versions: tuple[str, ...]
    promotion: Promotion
    n: int = 0
    version_counts: tuple[tuple[str | None, int], ...] = ()
    bins: tuple[LearningBin, ...] = ()

    @property
    def omitted(self) -> int:
        """Decisions counted but not listed in `rows`."""
        return self.n - len(self.rows)


LEARNING_COLUMNS = ("navigator_version", "node_id", "correct", "vlm_ms", "nav_outcome")


def _learning_rows(a: Analysis, d: pl.LazyFrame, n: int) -> tuple[LearningRow, ...]:
    if n <= 2 * LISTED:
        parts = [(1, in_log_order(d, *LEARNING_COLUMNS))]
    else:
        head = first_in_log_order(d, LISTED, *LEARNING_COLUMNS)
        parts = [(1, head), (n - LISTED + 1, in_log_order(d, *LEARNING_COLUMNS, last=LISTED))]
    return tuple(
        LearningRow(
            start + i,
            r["file"],
            r["line"],
            r["navigator_version"],
            r["node_id"],
            a.target_label(r["node_id"]),
            bool(r["correct"]),
            r["vlm_ms"],
            r["nav_outcome"],
        )
        for start, frame in parts
        for i, r in enumerate(frame.iter_rows(named=True))
    )


def learning_bins(trace: pl.DataFrame, dominant: int | None) -> tuple[LearningBin, ...]:
    """Fig. 8's bins of a trace (`vlm_ms`, `correct`, `node_id` in log order), <= MAX_BARS."""
    n = trace.height
    size = -(-n // MAX_BARS)
    i = pl.col("i")
    hit = (pl.col("node_id") == dominant).fill_null(False).cast(pl.Int64)
    bins = (
        trace.with_row_index("i")
        .with_columns(running=hit.cum_sum() / (i + 1))
        .group_by(i // size, maintain_order=True)
        .agg(
            first=i.min() + 1,
            last=i.max() + 1,
            vlm_s=pl.col("vlm_ms").fill_null(0.0).mean() / 1000,
            share=pl.col("correct").fill_null(False).mean(),
            consistency=pl.col("running").last(),
        )
    )
    return tuple(
        LearningBin(int(f), int(la), float(v), float(s), float(c))
        for _, f, la, v, s, c in bins.iter_rows()
    )


def learning(a: Analysis, sel: Selection) -> Learning:
    """Table 10 on the selection (the paper's: S3new, L3b_vlm, xplorer-c, session A)."""
    d, n = pick(a, sel, "learning")
    counts = _counts(d, "node_id", "instruction", "navigator_version")
    node, count = _dominant(d, counts, "node_id")
    instruction, _ = _dominant(d, counts, "instruction")
    consistency = count / n
    crit = a.env.policy.promotion
    l3b = int(aggregate(d, l3b=(pl.col("resolution_method") == L3B).sum())["l3b"])
    promo = Promotion(n, consistency, l3b, crit.min_frequency, crit.min_consistency, crit.min_l3b)
    per_version = counts.group_by("navigator_version").agg(pl.col("n").sum())
    version_counts = tuple(
        sorted(((v, int(k)) for v, k in per_version.iter_rows()), key=lambda x: str(x[0]))
    )
    dominant = node if isinstance(node, int) else None
    bins: tuple[LearningBin, ...] = ()
    if n > MAX_BARS:
        bins = learning_bins(ordered(d, "vlm_ms", "correct", "node_id"), dominant)
    return Learning(
        sel,
        str(instruction),
        _learning_rows(a, d, n),
        int(counts["correct"].sum()),
        describe(sample(d, "vlm_ms")),
        dominant,
        consistency,
        tuple(sorted(v for v, _ in version_counts if v is not None)),
        promo,
        n,
        version_counts,
        bins,
    )


# ---------------------------------------------------------------- transfer (Table 11)


@dataclass(frozen=True, slots=True)
class TransferRow:
    """One line of Table 11: a scenario, or a total over a resolution method."""

    category: str
    scenario: str | None
    instruction: str | None
    n: int
    method: str | None
    node_id: int | None
    target: str
    correct: int
    resolve_ms: Describe
    nav_success: int


@dataclass(frozen=True, slots=True)
class Transfer:
    """Table 11 plus the XY error of missed versus completed runs (§7.2, Fig. 11)."""

    selection: Selection
    rows: tuple[TransferRow, ...]
    xy_complete: Describe | None
    xy_missed: Describe | None


def _transfer_row(
    a: Analysis,
    category: str,
    scenario: str | None,
    g: pl.LazyFrame,
    counts: pl.DataFrame,
    total: bool,
) -> TransferRow:
    """One row from its decisions (`g`) and their counts per (scenario, method, node, text)."""
    method, _ = _dominant(g, counts, "resolution_method")
    if counts["resolution_method"].n_unique() > 1:
        method = "mixed"
    node: object | None = None
    instruction: object | None = None
    if not total:
        node, _ = _dominant(g, counts, "node_id")
        instruction, _ = _dominant(g, counts, "instruction")
    node_id = node if isinstance(node, int) else None
    return TransferRow(
        category,
        scenario,
        instruction if isinstance(instruction, str) else None,
        int(counts["n"].sum()),
        method if isinstance(method, str) else None,
        node_id,
        a.target_label(node_id) if node_id is not None else "",
        int(counts["correct"].sum()),
        describe(sample(g, "resolve_ms")),
        int(counts["complete"].sum()),
    )


TRANSFER_KEYS = ("scenario", "resolution_method", "node_id", "instruction")


def transfer_groups(a: Analysis, counts: pl.DataFrame) -> list[tuple[str, str | None, pl.Expr]]:
    """(category, scenario, the row's decisions as a filter) of every Table 11 row: scenarios,
    then the totals; `counts` (per scenario and method at least) says which rows occur."""
    groups: list[tuple[str, str | None, pl.Expr]] = []
    present = set(counts["scenario"].drop_nulls().to_list())
    for s in a.scenarios.scenarios:
        if s.id in present:
            groups.append((s.category, s.id, pl.col("scenario") == s.id))
    methods = set(counts["resolution_method"].drop_nulls().to_list())
    for label, method in (("All M3", M3), ("All deterministic", DET), ("All L3b", L3B)):
        if method in methods:
            groups.append((label, None, pl.col("resolution_method") == method))
    groups.append(("Total", None, pl.lit(True)))
    return groups


def transfer(a: Analysis, sel: Selection) -> Transfer:
    """Table 11 on the selection's scenario subset (the paper's: session B, xplorer-b)."""
    d, _ = pick(a, replace_subset(sel), "transfer")
    counts = _counts(d, *TRANSFER_KEYS)
    rows = [
        _transfer_row(
            a, category, scenario, d.filter(where), counts.filter(where), total=scenario is None
        )
        for category, scenario, where in transfer_groups(a, counts)
    ]
    xy_c = sample(d.filter(pl.col("nav_outcome") == COMPLETE), "xy_error_m")
    xy_m = sample(d.filter(pl.col("nav_outcome") != COMPLETE), "xy_error_m")
    return Transfer(
        replace_subset(sel),
        tuple(rows),
        describe(xy_c) if xy_c else None,
        describe(xy_m) if xy_m else None,
    )


def replace_subset(sel: Selection) -> Selection:
    """The same selection restricted to scenario-classified decisions."""
    return replace(sel, subset=True)  # keeps the CLI flags for the error message


# ---------------------------------------------------------------- concurrent (Table 12)


@dataclass(frozen=True, slots=True)
class ConcurrentDecision:
    """One robot's half of a concurrent pair."""

    platform: str
    scenario: str | None
    instruction: str | None
    method: str | None
    node_id: int | None
    correct: bool
    nav_outcome: str | None
    file: str
    digest: str | None
    line: int = 0  # with `file`, the record (the report's evidence links)


@dataclass(frozen=True, slots=True)
class Pair:
    """Decisions of different robots issued together."""

    label: str
    decisions: tuple[ConcurrentDecision, ...]


@dataclass(frozen=True, slots=True)
class Concurrent:
    """Table 12 and its integrity checks (one digest, one platform per file)."""

    selection: Selection
    platforms: tuple[str, ...]
    pairs: tuple[Pair, ...]
    digests: tuple[str, ...]
    single_platform_files: bool
    n_pairs: int = 0  # all of them; `pairs` lists the first and last LISTED beyond 2 x LISTED
    all_complete: bool = False  # every decision of the selection correct and complete

    @property
    def omitted(self) -> int:
        """Pairs counted but not listed."""
        return self.n_pairs - len(self.pairs)


CONCURRENT_COLUMNS = (
    "timestamp", "file", "line", "platform_id", "scenario", "instruction", "resolution_method",
    "node_id", "correct", "nav_outcome", "memory_digest_hash",
)  # fmt: skip


def concurrent(a: Analysis, sel: Selection, pair_label_pattern: str | None = None) -> Concurrent:
    """Table 12: chronological pairs, one decision per platform (the paper's: session C)."""
    plan, _ = pick(a, sel, "concurrent")
    # Pairs are formed walking the selection in time order: only the order and the robot of
    # each decision are held for it (file and platform as categoricals, ~30 bytes a decision),
    # then the listed pairs' decisions are read back; the checks are aggregates.
    trace = ordered(
        plan.with_columns(pl.col("platform_id").cast(pl.Categorical)),
        "file",
        "line",
        "platform_id",
        by="timestamp",
        categorical=True,
    )
    # A robot already in the current pair starts the next pair.
    pair_of = array("q")
    current: set[object] = set()
    for platform in trace["platform_id"].to_physical().fill_null(-1).to_list():
        if not pair_of or platform in current:
            current = set()
            pair_of.append(pair_of[-1] + 1 if pair_of else 0)
        else:
            pair_of.append(pair_of[-1])
        current.add(platform)
    n_pairs = pair_of[-1] + 1 if pair_of else 0
    labels = [str(i + 1) for i in range(n_pairs)]
    pairs_col = pl.Series("_pair", pair_of, dtype=pl.Int64)
    if pair_label_pattern:
        pattern = re.compile(pair_label_pattern)
        in_pair = trace.select(pairs_col, "file").unique()
        label_of: dict[str, str | None] = {}
        found: list[set[str]] = [set() for _ in range(n_pairs)]
        for i, f in in_pair.iter_rows():
            if f not in label_of:
                m = pattern.search(str(f))
                label_of[f] = m.group(1) if m else None
            if (label := label_of[f]) is not None:
                found[i].add(label)
        labels = [next(iter(f)) if len(f) == 1 else x for f, x in zip(found, labels, strict=True)]
    order = sorted(range(n_pairs), key=lambda i: (len(labels[i]), labels[i]))
    if n_pairs > 2 * LISTED:  # the first and the last pairs, the rest counted
        order = order[:LISTED] + order[-LISTED:]
    listed = (
        trace.select(pl.col("file").cast(pl.String), "line", pairs_col)
        .with_row_index("_at")
        .filter(pl.col("_pair").is_in(order))
    )
    kept = collect_one(
        plan.select(CONCURRENT_COLUMNS).join(listed.lazy(), on=["file", "line"], how="inner")
    ).sort("_at")
    rows: dict[int, list[dict[str, object]]] = {}
    for r in kept.iter_rows(named=True):
        rows.setdefault(int(str(r["_pair"])), []).append(r)
    pairs = [Pair(labels[i], _halves(rows[i])) for i in order]
    done = (pl.col("correct").fill_null(False) & (pl.col("nav_outcome") == COMPLETE)).fill_null(
        False
    )
    checks = aggregate(
        plan,
        platforms=pl.col("platform_id").drop_nulls().unique().sort().implode(),
        digests=pl.col("memory_digest_hash").drop_nulls().unique().sort().implode(),
        done=done.all(),
    )
    per_file = collect_one(plan.group_by("file").agg(k=pl.col("platform_id").n_unique()))
    return Concurrent(
        sel,
        tuple(checks["platforms"]),
        tuple(pairs),
        tuple(checks["digests"]),
        bool((per_file["k"] == 1).all()),
        n_pairs,
        bool(checks["done"]),
    )


def _halves(g: list[dict[str, object]]) -> tuple[ConcurrentDecision, ...]:
    return tuple(
        ConcurrentDecision(
            str(x["platform_id"]),
            _opt_str(x["scenario"]),
            _opt_str(x["instruction"]),
            _opt_str(x["resolution_method"]),
            x["node_id"] if isinstance(x["node_id"], int) else None,
            bool(x["correct"]),
            _opt_str(x["nav_outcome"]),
            str(x["file"]),
            _opt_str(x["memory_digest_hash"]),
            int(str(x["line"])),
        )
        for x in sorted(g, key=lambda x: str(x["platform_id"]))
    )


def _opt_str(v: object) -> str | None:
    return v if isinstance(v, str) else None


# ---------------------------------------------------------------- latency (Fig. 10)


@dataclass(frozen=True, slots=True)
class LatencyGroup:
    """One side of the L3b-versus-L3a comparison."""

    label: str
    selection: Selection
    column: str
    stats: Describe


@dataclass(frozen=True, slots=True)
class Latency:
    """The Fig. 10 table: L3b VLM time on the learning robot vs L3a M3 resolve on the other."""

    l3b: LatencyGroup
    l3a: LatencyGroup

    @property
    def speedup(self) -> float:
        """Ratio of the means (the paper's 102,923×)."""
        return self.l3b.stats.mean / self.l3a.stats.mean


def latency_samples(
    a: Analysis, learn: Selection, xfer: Selection
) -> tuple[Sequence[float], Sequence[float]]:
    """The L3b VLM times (learning selection) and the L3a M3 resolve times (transfer robot)."""
    vlm = sample(pick(a, learn, "latency (L3b)")[0], "vlm_ms")
    m3_side = replace_subset(xfer).override(method=M3)
    m3 = sample(pick(a, m3_side, "latency (L3a M3)")[0], "resolve_ms")
    return vlm, m3


def latency(a: Analysis, learn: Selection, xfer: Selection) -> Latency:
    """L3b VLM ms (learning selection) against L3a M3 resolve ms (transfer selection)."""
    vlm, m3 = latency_samples(a, learn, xfer)
    return Latency(
        LatencyGroup(f"L3b VLM ({learn.platform or 'all'})", learn, "vlm_ms", describe(vlm)),
        LatencyGroup(
            f"L3a M3 ({xfer.platform or 'all'})",
            replace_subset(xfer).override(method=M3),
            "resolve_ms",
            describe(m3),
        ),
    )


# ---------------------------------------------------------------- fast path (SESSIONS.md)


@dataclass(frozen=True, slots=True)
class FastPathRow:
    """Fast-path count over a named denominator."""

    population: str
    session: str
    fast: int
    l3b: int
    escalated: int
    n: int

    @property
    def rate(self) -> float:
        """fast / n."""
        return self.fast / self.n if self.n else 0.0

    @property
    def rate_excluding_escalated(self) -> float:
        """fast / (n − failed L3b calls): the only convention schema 2.0 logs allow."""
        k = self.n - self.escalated
        return self.fast / k if k else 0.0


@dataclass(frozen=True, slots=True)
class FastPath:
    """Fast-path rates per session and overall, for all records and the scenario subset."""

    rows: tuple[FastPathRow, ...]
    semantic: int = 0  # semantic-step answers among the fast ones (schema 2.2 logs only)


def fastpath_scopes(a: Analysis) -> list[tuple[str, str, pl.Expr]]:
    """(population, session, the row's decisions as a filter) of every fast-path row."""
    scopes = []
    for population, where in (("all records", pl.lit(True)), ("scenario subset", INSIDE)):
        scopes += [(population, s, where & (pl.col("session_group") == s)) for s in a.sessions]
        if len(a.sessions) > 1:
            scopes.append((population, "+".join(a.sessions), where))
    return scopes


def fastpath(a: Analysis) -> FastPath:
    """L3a share of decisions, with each denominator named (SESSIONS.md)."""
    methods = pl.col("resolution_method")
    counts = collect_one(
        a.decisions.group_by("session_group", "scenario").agg(
            fast=fast_path_expr().sum(),
            l3b=(methods == L3B).sum(),
            escalated=(methods == ESCALATED).sum(),
            semantic=(fast_path_expr() & (methods == SEM)).sum(),
            n=pl.len(),
        )
    )
    rows = []
    for population, name, where in fastpath_scopes(a):
        g = counts.filter(where.fill_null(False))
        rows.append(
            FastPathRow(
                population,
                name,
                int(g["fast"].sum()),
                int(g["l3b"].sum()),
                int(g["escalated"].sum()),
                int(g["n"].sum()),
            )
        )
    return FastPath(tuple(rows), int(counts["semantic"].sum()))


# ---------------------------------------------------------------- how answers were found (2.2)


@dataclass(frozen=True, slots=True)
class AnswerRow:
    """One kind of answer in one session group (the funnel's `semantic_step` or
    `semantic_rewrite` row): its share of the decisions, and how many of those the post-arrival
    visual check confirmed (`checked`: the answers with a visual verdict, confirmed or not;
    pose-based checks are no verdict on the answer)."""

    kind: str
    session: str
    answers: int
    n: int
    confirmed: int
    checked: int


# (kind, the funnel row_type it is, its decisions as a filter)
ANSWER_KINDS = (
    ("semantic-step answers", "semantic_step", SEMANTIC_ANSWER),
    ("rewrite-assisted Steps 0-6 answers", "semantic_rewrite", REWRITE_ASSISTED),
)
# Only a visual check says whether an answer was right: a pose-based one (a POI with no visual
# signature, FIIR's restrooms) only says the robot stopped within the radius of the node, so it
# is no verdict on the answer (M2 leaves it out for the same reason).
VISUAL = pl.col("confirmation_method").ne_missing("pose_based")
CHECKED = pl.col("confirmed").is_not_null() & VISUAL
CONFIRMED = pl.col("confirmed").fill_null(False) & VISUAL


def _answer_scopes(
    a: Analysis, kinds: Sequence[str]
) -> list[tuple[int, str, tuple[str, ...], pl.Expr]]:
    """(kind index, session label, its session groups, the label's decisions) per answer row."""
    scopes: list[tuple[int, str, tuple[str, ...], pl.Expr]] = []
    for i, (kind, _, _) in enumerate(ANSWER_KINDS):
        if kind not in kinds:
            continue
        scopes += [(i, s, (s,), pl.col("session_group") == s) for s in a.sessions]
        if len(a.sessions) > 1:
            scopes.append((i, "+".join(a.sessions), a.sessions, pl.lit(True)))
    return scopes


def answer_scopes(a: Analysis, rows: Sequence[AnswerRow]) -> list[tuple[pl.Expr, pl.Expr]]:
    """(the session's decisions, the answers among them) of each row of `answers(a)`, in its
    order: the filters the rows were counted with."""
    return [
        (where, where & ANSWER_KINDS[i][2])
        for i, _, _, where in _answer_scopes(a, [r.kind for r in rows])
    ]


def answers(a: Analysis, funnel: Funnel) -> tuple[AnswerRow, ...]:
    """Semantic-step and rewrite-assisted answers per session; none, and no pass over the
    decisions, when the funnel (of the same analysis) found neither kind."""
    kinds = {row_type for _, row_type, _ in ANSWER_KINDS}
    if not any(r.row_type in kinds for r in funnel.rows):
        return ()
    aggs: dict[str, pl.Expr] = {"n": pl.len()}
    for i, (_, _, where) in enumerate(ANSWER_KINDS):
        hit = where.fill_null(False)
        aggs[f"k{i}"] = hit.sum()
        aggs[f"c{i}"] = (hit & CONFIRMED).sum()
        aggs[f"v{i}"] = (hit & CHECKED).sum()
    counts = collect_one(a.decisions.group_by("session_group").agg(**aggs))
    present = [kind for i, (kind, _, _) in enumerate(ANSWER_KINDS) if counts[f"k{i}"].sum() > 0]
    rows = []
    for i, session, groups, _ in _answer_scopes(a, present):
        g = counts.filter(pl.col("session_group").is_in(list(groups)))
        k, n, c, v = (int(g[col].sum()) for col in (f"k{i}", "n", f"c{i}", f"v{i}"))
        rows.append(AnswerRow(ANSWER_KINDS[i][0], session, k, n, c, v))
    return tuple(rows)


# ---------------------------------------------------------------- tests (Table 13)

ALPHA = 0.05


@dataclass(frozen=True, slots=True)
class TestRow:
    """One line of Table 13."""

    test: str
    variables: str
    statistic_name: str | None
    statistic: float | None
    pvalue: float | None
    n: int
    method: str
    interpretation: str
    low: float | None = None  # the 95% interval, where the result has one
    high: float | None = None
    key: str = ""  # the TestSpec's (which samples it ran on)


@dataclass(frozen=True)
class PaperTests:
    """Table 13: the named results and their rows, in the paper's order."""

    cp: ClopperPearson | None
    mwu: MannWhitney | None
    d: CohenD | None
    sw_m3: ShapiroWilk | None
    sw_det: ShapiroWilk | None
    sw_vlm: ShapiroWilk | None
    fisher: FisherExact | None
    mwu_det: MannWhitney | None
    rows: tuple[TestRow, ...]
    mwu_exact: MannWhitney | None = None
    rb: RankBiserial | None = None
    mwu_det_exact: MannWhitney | None = None
    rb_det: RankBiserial | None = None


def _effect(d: float) -> str:
    # Cohen's (1988) labels extended by Sawilowsky (2009): very large >= 1.2, huge >= 2.
    for bound, word in ((0.2, "negligible"), (0.5, "small"), (0.8, "medium"), (1.2, "large")):
        if abs(d) < bound:
            return word
    return "very large" if abs(d) < 2 else "huge (very large)"


def _normality(sw: ShapiroWilk) -> str:
    if sw.n > SHAPIRO_P_MAX_N:  # scipy's p is fitted up to this n
        verdict = "rejected" if sw.p < ALPHA else "not rejected"
        return f"normality {verdict} at α = {ALPHA} (n > {SHAPIRO_P_MAX_N:,}: p approximate)"
    if sw.p < ALPHA:
        return f"normality rejected at α = {ALPHA}"
    return f"normality not rejected at α = {ALPHA}" + (" (n < 10: low power)" if sw.n < 10 else "")


def _mwu_text(m: MannWhitney, what: str) -> str:
    sep = " (complete separation: U = n_x·n_y)" if m.u == m.u_max else ""
    if m.p < ALPHA:
        return f"{what} significantly greater (one-sided, α = {ALPHA}){sep}"
    return f"no significant difference (one-sided, α = {ALPHA})"


EXACT_METHOD = (
    "exact permutation distribution of U (every split of the pooled values; midranks, exact "
    "with ties), no continuity correction, greater"
)
RB_METHOD = "r = 2U/(n_x·n_y) − 1 (Kerby 2014), from U of the first sample"


def _rb_reading(r: RankBiserial) -> str:
    size = abs(r.statistic)
    if size == 1:
        return "complete separation: every value of one sample exceeds every value of the other"
    for bound, word in ((0.1, "negligible"), (0.3, "small"), (0.5, "medium")):
        if size < bound:
            return f"{word} effect"
    return "large effect"


def _mwu_method(m: MannWhitney) -> str:
    if m.method == "exact":
        return f"exact, {m.alternative}"
    cc = "with" if m.continuity else "without"
    return f"asymptotic normal, {cc} continuity correction, tie-corrected, {m.alternative}"


class TestResult(Protocol):
    """What every result of `stats/tests.py` shares (scipy's names)."""

    @property
    def statistic(self) -> float: ...

    @property
    def pvalue(self) -> float | None: ...


@dataclass(frozen=True)
class TestSpec:
    """One row of Table 13 before it is computed: what is tested, how, and how to read it."""

    key: str  # the PaperTests field the result goes to
    test: str
    variables: str
    symbol: str | None  # the statistic's name in the row (None: only p is reported)
    n: int
    run: Callable[[], TestResult]
    method: str | Callable[[Any], str]  # a callable reads the result (no text on failure)
    reading: Callable[[Any], str]


def _fisher_reading(f: FisherExact) -> str:
    return "no significant association" if f.pvalue >= ALPHA else "significant association"


def _row(spec: TestSpec, results: dict[str, Any]) -> TestRow:
    """Run one spec; a test the data cannot support gives a row saying why."""
    try:
        r = spec.run()
    except InsufficientData as exc:
        results[spec.key] = None
        method = spec.method if isinstance(spec.method, str) else ""
        return TestRow(
            spec.test, spec.variables, None, None, None, spec.n, method, str(exc), key=spec.key
        )
    results[spec.key] = r
    return TestRow(
        spec.test,
        spec.variables,
        spec.symbol,
        r.statistic if spec.symbol else None,
        r.pvalue,
        spec.n,
        spec.method if isinstance(spec.method, str) else spec.method(r),
        spec.reading(r),
        getattr(r, "low", None),
        getattr(r, "high", None),
        spec.key,
    )


def paper_tests(a: Analysis, learn: Selection, xfer: Selection) -> PaperTests:
    """Table 13 on the learning and transfer selections, one spec per row."""
    sub = replace_subset(xfer)
    on_b, _ = pick(a, sub, "tests")
    per = _counts(on_b, "resolution_method")

    def tally(method: str) -> tuple[int, int, int]:
        g = per.filter(pl.col("resolution_method") == method)
        return int(g["n"].sum()), int(g["correct"].sum()), int(g["complete"].sum())

    m3_n, m3_ok, m3_done = tally(M3)
    det_n, _, det_done = tally(DET)
    det = on_b.filter(pl.col("resolution_method") == DET)
    vlm, m3_ms = latency_samples(a, learn, xfer)
    det_ms = sample(det, "resolve_ms")
    where = xfer.platform or "all"
    table = ((m3_done, m3_n - m3_done), (det_done, det_n - det_done))
    n_t = len(vlm) + len(m3_ms)
    specs = [
        TestSpec(
            "cp", "Exact binomial (Clopper–Pearson)",
            f"M3 transfer accuracy on {where}: {m3_ok}/{m3_n}", "proportion",
            m3_n, lambda: clopper_pearson(m3_ok, m3_n),
            "exact beta interval (statsmodels proportion_confint, method='beta'), 95%",
            lambda cp: f"{cp.proportion:.0%}, 95% CI [{cp.low:.3f}, {cp.high:.3f}]",
        ),
        TestSpec(
            "mwu", "Mann–Whitney U",
            f"L3b time ({learn.platform or 'all'}, n={len(vlm)}) vs L3a time ({where}, "
            f"n={len(m3_ms)})", "U", n_t,
            lambda: mann_whitney(vlm, m3_ms, "greater", "asymptotic", True),
            _mwu_method, lambda m: _mwu_text(m, "L3b time"),
        ),
        TestSpec(
            "mwu_exact", "Mann–Whitney U (exact)",
            f"L3b time ({learn.platform or 'all'}, n={len(vlm)}) vs L3a time ({where}, "
            f"n={len(m3_ms)})", "U", n_t,
            lambda: mann_whitney_exact(vlm, m3_ms, "greater"),
            EXACT_METHOD, lambda m: _mwu_text(m, "L3b time"),
        ),
        TestSpec(
            "rb", "Rank-biserial correlation", "L3b vs L3a timing (Mann–Whitney effect size)",
            "r", n_t, lambda: rank_biserial(mann_whitney(vlm, m3_ms, "greater")),
            RB_METHOD, _rb_reading,
        ),
        TestSpec(
            "d", "Cohen's d", "L3b vs L3a timing", "d", n_t,
            lambda: cohen_d(vlm, m3_ms, "pooled_sample"),
            "pooled SD with n−1 weights: sqrt(((n1−1)s1² + (n2−1)s2²)/(n1+n2−2)); 95% CI by "
            "inverting the noncentral t (Steiger & Fouladi 1997)",
            lambda d: f"{_effect(d.d)} effect size"
            + (f", 95% CI [{d.low:.2f}, {d.high:.2f}]" if d.low is not None else ""),
        ),
        *(
            TestSpec(key, "Shapiro–Wilk", label, "W", len(values),
                     lambda v=values: shapiro_wilk(v), "scipy.stats.shapiro", _normality)  # type: ignore[misc]
            for key, label, values in (
                ("sw_m3", f"M3 resolve times ({where}, n={len(m3_ms)})", m3_ms),
                ("sw_det", f"Deterministic resolve ({where}, n={len(det_ms)})", det_ms),
                ("sw_vlm", f"{learn.scenario or 'L3b'} VLM times ({learn.platform or 'all'}, "
                           f"n={len(vlm)})", vlm),
            )
        ),
        TestSpec(
            "fisher", "Fisher's exact",
            f"M3 vs Det navigation success on {where}: "
            f"{table[0][0]}/{m3_n} vs {table[1][0]}/{det_n}", None,
            m3_n + det_n, lambda: fisher_exact(table),
            "two-sided, 2×2 (method × complete/missed)", _fisher_reading,
        ),
        TestSpec(
            "mwu_det", "Mann–Whitney U", f"Deterministic vs M3 resolve time on {where}", "U",
            len(det_ms) + len(m3_ms),
            lambda: mann_whitney(det_ms, m3_ms, "greater", "asymptotic", True),
            _mwu_method, lambda m: _mwu_text(m, "deterministic resolve time"),
        ),
        TestSpec(
            "mwu_det_exact", "Mann–Whitney U (exact)",
            f"Deterministic vs M3 resolve time on {where}", "U", len(det_ms) + len(m3_ms),
            lambda: mann_whitney_exact(det_ms, m3_ms, "greater"),
            EXACT_METHOD, lambda m: _mwu_text(m, "deterministic resolve time"),
        ),
        TestSpec(
            "rb_det", "Rank-biserial correlation",
            f"Deterministic vs M3 resolve time on {where} (Mann–Whitney effect size)", "r",
            len(det_ms) + len(m3_ms),
            lambda: rank_biserial(mann_whitney(det_ms, m3_ms, "greater")), RB_METHOD,
            _rb_reading,
        ),
    ]  # fmt: skip
    results: dict[str, Any] = {}
    rows = tuple(_row(spec, results) for spec in specs)
    return PaperTests(**results, rows=rows)
