"""The paper's tables computed from the classified decision frame, each a frozen result.

Every table carries the Selection it was computed on, so the denominator is always named.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Protocol

import polars as pl

from sasctl.audit.record import Method, Outcome
from sasctl.env import Promotion as Criteria
from sasctl.stats.data import Analysis, Selection, pick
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
L3B = Method.L3B_VLM.value
ESCALATED = Method.ESCALATED.value
COMPLETE = Outcome.MISSION_COMPLETE.value


def _complete(frame: pl.DataFrame) -> int:
    return int((frame["nav_outcome"] == COMPLETE).sum())


def _correct(frame: pl.DataFrame) -> int:
    return int(frame["correct"].fill_null(False).sum())


def _values(frame: pl.DataFrame, column: str) -> list[float]:
    return [float(v) for v in frame[column].drop_nulls().to_list()]


def _dominant(values: list[object]) -> tuple[object, int]:
    """Most frequent value and its count; ties go to the value seen first (stable)."""
    counts = Counter(values)
    best = max(counts.values())
    return next(v for v in values if counts[v] == best), best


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


def funnel_groups(a: Analysis) -> list[tuple[str, str, pl.DataFrame]]:
    """(row_type, label, decisions) of every funnel line, in the published order."""
    d = a.decisions
    labels = a.scenarios.funnel_labels
    inside = d.filter(pl.col("scenario").is_not_null())
    outside = d.filter(pl.col("scenario").is_null())
    logged = labels.get("logged_decisions", "all decision records").format(files=len(a.files))
    groups = [("logged_decisions", logged, d)]
    # Scenario rows in id order, as the authors' CSV lists them; only scenarios that occur.
    # One partition pass per key, not a filter per value (a fleet has thousands of instructions).
    for (sid,), frame in sorted(inside.partition_by("scenario", as_dict=True).items()):
        groups.append(("scenario_classified", str(sid), frame))
    groups.append(("scenario_subtotal", labels.get("scenario_subtotal", "classified"), inside))
    said = outside.filter(pl.col("instruction").is_not_null())
    out = [
        ("outside_scenario_subset", str(ins), frame)
        for (ins,), frame in said.partition_by("instruction", as_dict=True).items()
    ]
    out.sort(key=lambda g: (-g[2].height, g[1]))
    groups.extend(out)
    groups.append(("outside_subtotal", labels.get("outside_subtotal", "not classified"), outside))
    return groups


def funnel(a: Analysis) -> Funnel:
    """The inclusion funnel of the dataset's docs/ac_inclusion_funnel.csv, from the logs."""
    sessions = a.sessions

    def row(row_type: str, label: str, frame: pl.DataFrame) -> FunnelRow:
        per = frame.group_by("session_group").len()
        counts = dict(zip(per["session_group"], per["len"], strict=True))
        vals = tuple(int(counts.get(s, 0)) for s in sessions)
        return FunnelRow(row_type, label, vals, sum(vals))

    return Funnel(sessions, tuple(row(*g) for g in funnel_groups(a)))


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
class Learning:
    """Table 10: per decision of one instruction on one platform, with the summary."""

    selection: Selection
    instruction: str
    rows: tuple[LearningRow, ...]
    correct: int
    vlm_ms: Describe
    dominant_node: int | None
    consistency: float
    versions: tuple[str, ...]
    promotion: Promotion


def learning(a: Analysis, sel: Selection) -> Learning:
    """Table 10 on the selection (the paper's: S3new, L3b_vlm, xplorer-c, session A)."""
    d = pick(a, sel, "learning")
    rows = tuple(
        LearningRow(
            i + 1,
            r["file"],
            r["line"],
            r["navigator_version"],
            r["node_id"],
            a.target_label(r["node_id"]),
            bool(r["correct"]),
            r["vlm_ms"],
            r["nav_outcome"],
        )
        for i, r in enumerate(d.iter_rows(named=True))
    )
    node, count = _dominant(d["node_id"].to_list())
    instruction, _ = _dominant(d["instruction"].to_list())
    consistency = count / d.height
    crit = a.env.policy.promotion
    promo = Promotion(
        d.height,
        consistency,
        int((d["resolution_method"] == L3B).sum()),
        crit.min_frequency,
        crit.min_consistency,
        crit.min_l3b,
    )
    versions = tuple(sorted(set(d["navigator_version"].drop_nulls().to_list())))
    return Learning(
        sel,
        str(instruction),
        rows,
        _correct(d),
        describe(_values(d, "vlm_ms")),
        node if isinstance(node, int) else None,
        consistency,
        versions,
        promo,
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
    a: Analysis, category: str, scenario: str | None, g: pl.DataFrame, total: bool
) -> TransferRow:
    method, _ = _dominant(g["resolution_method"].to_list())
    if len(set(g["resolution_method"].to_list())) > 1:
        method = "mixed"
    node: object | None = None
    instruction: object | None = None
    if not total:
        node, _ = _dominant(g["node_id"].to_list())
        instruction, _ = _dominant(g["instruction"].to_list())
    node_id = node if isinstance(node, int) else None
    return TransferRow(
        category,
        scenario,
        instruction if isinstance(instruction, str) else None,
        g.height,
        method if isinstance(method, str) else None,
        node_id,
        a.target_label(node_id) if node_id is not None else "",
        _correct(g),
        describe(_values(g, "resolve_ms")),
        _complete(g),
    )


def transfer_groups(a: Analysis, d: pl.DataFrame) -> list[tuple[str, str | None, pl.DataFrame]]:
    """(category, scenario, decisions) of every Table 11 row: scenarios, then the totals."""
    groups: list[tuple[str, str | None, pl.DataFrame]] = []
    for s in a.scenarios.scenarios:
        g = d.filter(pl.col("scenario") == s.id)
        if g.height:
            groups.append((s.category, s.id, g))
    for label, method in (("All M3", M3), ("All deterministic", DET), ("All L3b", L3B)):
        g = d.filter(pl.col("resolution_method") == method)
        if g.height:
            groups.append((label, None, g))
    groups.append(("Total", None, d))
    return groups


def transfer(a: Analysis, sel: Selection) -> Transfer:
    """Table 11 on the selection's scenario subset (the paper's: session B, xplorer-b)."""
    d = pick(a, replace_subset(sel), "transfer")
    rows = [
        _transfer_row(a, category, scenario, g, total=scenario is None)
        for category, scenario, g in transfer_groups(a, d)
    ]
    done = d.filter(pl.col("nav_outcome") == COMPLETE)
    missed = d.filter(pl.col("nav_outcome") != COMPLETE)
    xy_c = _values(done, "xy_error_m")
    xy_m = _values(missed, "xy_error_m")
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


def concurrent(a: Analysis, sel: Selection, pair_label_pattern: str | None = None) -> Concurrent:
    """Table 12: chronological pairs, one decision per platform (the paper's: session C)."""
    d = pick(a, sel, "concurrent").sort(["timestamp", "file", "line"], nulls_last=True)
    groups: list[list[dict[str, object]]] = []
    for r in d.iter_rows(named=True):
        # A robot already in the current pair starts the next pair.
        if not groups or any(x["platform_id"] == r["platform_id"] for x in groups[-1]):
            groups.append([])
        groups[-1].append(r)
    pattern = re.compile(pair_label_pattern) if pair_label_pattern else None
    pairs = []
    for i, g in enumerate(groups):
        label = str(i + 1)
        if pattern:
            found = {m.group(1) for x in g if (m := pattern.search(str(x["file"])))}
            if len(found) == 1:
                label = found.pop()
        halves = tuple(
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
        pairs.append(Pair(label, halves))
    pairs.sort(key=lambda p: (len(p.label), p.label))
    per_file = d.group_by("file").agg(pl.col("platform_id").n_unique().alias("k"))
    return Concurrent(
        sel,
        tuple(sorted(d["platform_id"].drop_nulls().unique().to_list())),
        tuple(pairs),
        tuple(sorted(d["memory_digest_hash"].drop_nulls().unique().to_list())),
        bool((per_file["k"] == 1).all()),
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
) -> tuple[list[float], list[float]]:
    """The L3b VLM times (learning selection) and the L3a M3 resolve times (transfer robot)."""
    vlm = _values(pick(a, learn, "latency (L3b)"), "vlm_ms")
    m3 = _values(
        pick(a, replace_subset(xfer).override(method=M3), "latency (L3a M3)"), "resolve_ms"
    )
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


def fastpath_scopes(a: Analysis) -> list[tuple[str, str, pl.DataFrame]]:
    """(population, session, decisions) of every fast-path row."""
    d = a.decisions
    scopes = []
    for population, frame in (
        ("all records", d),
        ("scenario subset", d.filter(pl.col("scenario").is_not_null())),
    ):
        scopes += [(population, s, frame.filter(pl.col("session_group") == s)) for s in a.sessions]
        if len(a.sessions) > 1:
            scopes.append((population, "+".join(a.sessions), frame))
    return scopes


def fastpath(a: Analysis) -> FastPath:
    """L3a share of decisions, with each denominator named (SESSIONS.md)."""
    rows = []
    for population, name, g in fastpath_scopes(a):
        methods = g["resolution_method"]
        rows.append(
            FastPathRow(
                population,
                name,
                int(g.select(fast_path_expr().sum()).item()),
                int((methods == L3B).sum()),
                int((methods == ESCALATED).sum()),
                g.height,
            )
        )
    return FastPath(tuple(rows))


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
    on_b = pick(a, sub, "tests")
    m3 = on_b.filter(pl.col("resolution_method") == M3)
    det = on_b.filter(pl.col("resolution_method") == DET)
    vlm, m3_ms = latency_samples(a, learn, xfer)
    det_ms = _values(det, "resolve_ms")
    where = xfer.platform or "all"
    table = (
        (_complete(m3), m3.height - _complete(m3)),
        (_complete(det), det.height - _complete(det)),
    )
    n_t = len(vlm) + len(m3_ms)
    specs = [
        TestSpec(
            "cp", "Exact binomial (Clopper–Pearson)",
            f"M3 transfer accuracy on {where}: {_correct(m3)}/{m3.height}", "proportion",
            m3.height, lambda: clopper_pearson(_correct(m3), m3.height),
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
            f"{table[0][0]}/{m3.height} vs {table[1][0]}/{det.height}", None,
            m3.height + det.height, lambda: fisher_exact(table),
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
