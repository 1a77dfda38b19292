"""Render the stats results: rich tables on a terminal, JSON, CSV and Markdown.

Each result becomes a View: raw rows (JSON, CSV), display rows (table, Markdown) and the notes
that name the denominator and the conventions. The report reuses `markdown(view)`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from sasctl.audit.record import Method
from sasctl.render import Format, json_text, out, print_rows, table_text, warn
from sasctl.stats.discrepancies import DIFFERS, Check
from sasctl.stats.rates import RateRow, rates
from sasctl.stats.tables import (
    Concurrent,
    FastPath,
    Funnel,
    Latency,
    Learning,
    PaperTests,
    Transfer,
)
from sasctl.stats.tests import Describe

if TYPE_CHECKING:  # types only: rendering never runs the sweep
    from sasctl.stats.results import Results
    from sasctl.stats.sensitivity import Sensitivity, SweepRow


@dataclass(frozen=True)
class View:
    """A table ready for any output format."""

    title: str
    columns: list[str]
    raw: list[dict[str, Any]]
    display: list[dict[str, Any]]
    notes: list[str] = field(default_factory=list)
    json: Any = None  # JSON document when it is not simply `raw`
    csv_text: str | None = None  # exact CSV bytes when a published file fixes them
    csv_columns: list[str] | None = None  # CSV/JSON-only columns (e.g. the test method)


def num(v: float | None, digits: int = 3) -> str:
    """Fixed decimals with thousands separators; empty for a missing value."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return f"{v:,.{digits}f}"


def pval(p: float | None) -> str:
    """p-values: three significant digits, scientific below 0.001."""
    if p is None:
        return ""
    return f"{p:.3g}" if p >= 1e-3 else f"{p:.3e}"


def frac(k: int, n: int) -> str:
    """`28/33 (85%)`."""
    return f"{k}/{n} ({k / n:.0%})" if n else f"{k}/{n}"


def mean_sd(s: Describe, digits: int = 3) -> str:
    """`0.063 ± 0.008` (sample SD)."""
    return f"{num(s.mean, digits)} ± {num(s.sd, digits)}"


def describe_json(s: Describe | None) -> dict[str, Any] | None:
    """A Describe as plain data."""
    if s is None:
        return None
    return {
        "n": s.n,
        "mean": s.mean,
        "sd": _finite(s.sd),
        "sd_population": s.sd_population,
        "min": s.min,
        "median": s.median,
        "max": s.max,
    }


def _finite(v: float | None) -> float | None:
    return None if v is None or math.isnan(v) or math.isinf(v) else v


# ---------------------------------------------------------------- builders


def funnel_view(f: Funnel) -> View:
    """The inclusion funnel; CSV is byte-identical to docs/ac_inclusion_funnel.csv (CRLF)."""
    cols = ["row_type", "label", *f.sessions, "total"]
    raw: list[dict[str, Any]] = [
        {"row_type": r.row_type, "label": r.label, **dict(zip(f.sessions, r.counts, strict=True)),
         "total": r.total}
        for r in f.rows
    ]  # fmt: skip
    buf = io.StringIO()
    w = csv.writer(buf)  # the csv module's default line ending is CRLF, as in the published file
    w.writerow(cols)
    for r in raw:
        w.writerow([r[c] for c in cols])
    notes = [
        "scenario rows: decisions whose instruction matches a pattern of the scenario file; "
        "outside rows: every other instruction, by count; row labels come from the scenario file",
        "`--format csv` writes CRLF line endings, like the published docs/ac_inclusion_funnel.csv",
    ]
    if any(r.row_type.startswith("semantic_") for r in f.rows):  # schema 2.2 logs only
        notes.append(
            "semantic rows: how answers were found, apart from which step answered (a rewrite-"
            f"assisted answer is logged {Method.M3_PREFERENCE} or {Method.DETERMINISTIC}); a "
            "rewrite rule row counts the rewrite-assisted answers it took part in (one answer may "
            "have several rules); confirmation rates: `sasctl stats rates`"
        )
    return View("Inclusion funnel", cols, raw, raw, notes, csv_text=buf.getvalue())


def learning_view(le: Learning) -> View:
    """Table 10 with its summary line and promotion verdict."""
    cols = ["decision", "target", "correct", "vlm_ms", "nav_outcome", "navigator_version", "source"]
    raw: list[dict[str, Any]] = [
        {
            "decision": r.decision,
            "node_id": r.node_id,
            "target": r.target,
            "correct": r.correct,
            "vlm_ms": r.vlm_ms,
            "nav_outcome": r.nav_outcome,
            "navigator_version": r.navigator_version,
            "source": f"{r.file}:{r.line}",
        }
        for r in le.rows
    ]
    display = [
        {**r, "correct": "✓" if r["correct"] else "✗", "vlm_ms": num(r["vlm_ms"], 0)} for r in raw
    ]
    s, p = le.vlm_ms, le.promotion
    n = le.n
    if le.omitted:  # the first and the last decisions are listed, the rest counted
        half = len(raw) // 2
        display.insert(half, {"decision": f"… {le.omitted:,} more", "target": "not listed"})
    display.append(
        {
            "decision": "Summary",
            "correct": frac(le.correct, n),
            "vlm_ms": f"{num(s.mean, 0)} ± {num(s.sd_population, 0)} (pop.) / ± {num(s.sd, 0)}",
        }
    )
    verdict = "promoted" if p.promoted else "NOT promoted"
    notes = [
        f"denominator: {le.selection.describe()} ({n} decisions); instruction: {le.instruction!r}",
        f"VLM ms: mean {num(s.mean, 1)}, SD {num(s.sd_population, 1)} population (÷n, Table 10) "
        f"or {num(s.sd, 1)} sample (÷n−1, Fig. 10); min {num(s.min, 1)}, max {num(s.max, 1)}",
        f"consistency {le.consistency:.2f} to node {le.dominant_node}; navigator versions at "
        f"startup: {', '.join(le.versions) or 'unknown'}",
        f"§5.2 criteria on these decisions alone: frequency {p.frequency} ≥ {p.min_frequency}, "
        f"consistency {p.consistency:.2f} ≥ {p.min_consistency:.2f}, L3b {p.l3b} ≥ {p.min_l3b}: "
        f"{verdict}",
    ]
    if le.omitted:
        notes.append(
            f"listed: the first and the last {len(raw) // 2} of the {n:,} decisions "
            f"({le.omitted:,} in between counted in the summary, not listed)"
        )
    doc = {
        "selection": le.selection.describe(),
        "instruction": le.instruction,
        "decisions": raw,
        "summary": {
            "n": n,
            "correct": le.correct,
            "consistency": le.consistency,
            "dominant_node": le.dominant_node,
            "vlm_ms": describe_json(s),
            "navigator_versions": list(le.versions),
            **({"not_listed": le.omitted} if le.omitted else {}),
            "promotion": {
                "frequency": p.frequency,
                "consistency": p.consistency,
                "l3b": p.l3b,
                "promoted": p.promoted,
            },
        },
    }
    return View("Table 10 — learning cycle", cols, raw, display, notes, doc)


TRANSFER_COLS = [
    "category",
    "instruction",
    "n",
    "method",
    "node_id",
    "correct",
    "resolve_ms_mean",
    "resolve_ms_sd",
    "nav_success",
]


def transfer_view(t: Transfer) -> View:
    """Table 11 plus the XY-error split of Fig. 11."""
    raw: list[dict[str, Any]] = [
        {
            "category": r.category,
            "scenario": r.scenario,
            "instruction": r.instruction,
            "n": r.n,
            "method": r.method,
            "node_id": r.node_id,
            "target": r.target,
            "correct": r.correct,
            "resolve_ms_mean": r.resolve_ms.mean,
            "resolve_ms_sd": _finite(r.resolve_ms.sd),
            "resolve_ms_sd_population": r.resolve_ms.sd_population,
            "nav_success": r.nav_success,
        }
        for r in t.rows
    ]
    display = [
        {
            "category": r.category,
            "instruction": (f"{r.scenario}: {r.instruction}" if r.scenario else ""),
            "n": r.n,
            "method": r.method,
            "node_id": r.target,
            "correct": f"{r.correct}/{r.n}",
            "resolve_ms_mean": num(r.resolve_ms.mean),
            "resolve_ms_sd": f"{num(r.resolve_ms.sd)} ({num(r.resolve_ms.sd_population)})",
            "nav_success": frac(r.nav_success, r.n),
        }
        for r in t.rows
    ]
    notes = [
        f"denominator: {t.selection.describe()}",
        "resolve_ms_sd: sample SD (÷n−1), in brackets the population SD (÷n); "
        "the paper's Table 11 mixes the two (see the discrepancy list)",
    ]
    if t.xy_missed and t.xy_complete:
        notes.append(
            f"XY error: missed runs mean {num(t.xy_missed.mean, 2)} m (median "
            f"{num(t.xy_missed.median, 2)} m, n={t.xy_missed.n}); completed runs mean "
            f"{num(t.xy_complete.mean, 2)} m (median {num(t.xy_complete.median, 2)} m, "
            f"n={t.xy_complete.n})"
        )
    return View("Table 11 — cross-robot transfer", TRANSFER_COLS, raw, display, notes, raw)


def concurrent_view(c: Concurrent) -> View:
    """Table 12: one row per pair, one column group per platform."""
    cols = ["pair"]
    for p in c.platforms:
        cols += [f"{p} instruction", f"{p} node", f"{p} outcome"]
    raw: list[dict[str, Any]] = []
    display: list[dict[str, Any]] = []
    for pair in c.pairs:
        r: dict[str, Any] = {"pair": pair.label, "decisions": []}
        disp: dict[str, Any] = {"pair": pair.label}
        for h in pair.decisions:
            r["decisions"].append(
                {
                    "platform_id": h.platform,
                    "scenario": h.scenario,
                    "instruction": h.instruction,
                    "method": h.method,
                    "node_id": h.node_id,
                    "correct": h.correct,
                    "nav_outcome": h.nav_outcome,
                    "file": h.file,
                    "memory_digest_hash": h.digest,
                }
            )
            disp[f"{h.platform} instruction"] = f"{h.scenario or '-'}: {h.instruction}"
            disp[f"{h.platform} node"] = f"{h.node_id} {'✓' if h.correct else '✗'}"
            disp[f"{h.platform} outcome"] = h.nav_outcome
        raw.append(r)
        display.append(disp)
    if c.omitted:  # the first and the last pairs are listed, the rest counted
        display.insert(len(display) // 2, {"pair": f"… {c.omitted:,} more (not listed)"})
    notes = [
        f"denominator: {c.selection.describe()}; "
        "pairs formed in time order, one decision per robot",
        f"digests loaded: {', '.join(d[:8] for d in c.digests) or 'none recorded'} "
        f"({'one shared digest' if len(c.digests) == 1 else 'NOT one digest'}); "
        f"every file holds one platform: {'yes' if c.single_platform_files else 'NO'}",
    ]
    if c.omitted:
        notes.append(
            f"listed: the first and the last {len(raw) // 2} of the {c.n_pairs:,} pairs "
            f"({c.omitted:,} in between not listed)"
        )
    doc = {
        "selection": c.selection.describe(),
        **({"pairs_not_listed": c.omitted} if c.omitted else {}),
        "pairs": raw,
        "digests": list(c.digests),
        "single_platform_files": c.single_platform_files,
    }
    csv_text = table_text(display, cols, Format.csv)
    return View("Table 12 — concurrent operation", cols, raw, display, notes, doc, csv_text)


def latency_view(lat: Latency) -> View:
    """The Fig. 10 statistics table: L3b against L3a M3."""
    cols = ["group", "n", "mean_ms", "sd_ms", "sd_population_ms", "min_ms", "max_ms", "speedup"]
    raw: list[dict[str, Any]] = []
    for g, speed in ((lat.l3b, lat.speedup), (lat.l3a, None)):
        s = g.stats
        raw.append(
            {
                "group": g.label,
                "selection": g.selection.describe(),
                "column": g.column,
                "n": s.n,
                "mean_ms": s.mean,
                "sd_ms": _finite(s.sd),
                "sd_population_ms": s.sd_population,
                "median_ms": s.median,
                "min_ms": s.min,
                "max_ms": s.max,
                "speedup": speed,
            }
        )
    digits = [0, 3]
    display = [
        {
            "group": r["group"],
            "n": r["n"],
            **{
                k: num(r[k], d)
                for k in ("mean_ms", "sd_ms", "sd_population_ms", "min_ms", "max_ms")
            },
            "speedup": f"{num(r['speedup'], 0)}×" if r["speedup"] else "",
        }
        for r, d in zip(raw, digits, strict=True)
    ]
    notes = [f"{g.label}: {g.selection.describe()}, column {g.column}" for g in (lat.l3b, lat.l3a)]
    notes.append("speedup = ratio of means; sd_ms is the sample SD (÷n−1)")
    return View("Latency — L3b VLM versus L3a M3 (Fig. 10)", cols, raw, display, notes, raw)


def fastpath_view(fp: FastPath) -> View:
    """Fast-path rates with the denominator named on every row."""
    cols = ["population", "session", "fast", "l3b", "escalated", "n", "rate"]
    raw: list[dict[str, Any]] = [
        {
            "population": r.population,
            "session": r.session,
            "fast": r.fast,
            "l3b": r.l3b,
            "escalated": r.escalated,
            "n": r.n,
            "rate": r.rate,
            "rate_excluding_escalated": r.rate_excluding_escalated,
        }
        for r in fp.rows
    ]
    display = [{**r, "rate": f"{r['fast']}/{r['n']} = {r['rate']:.1%}"} for r in raw]
    fast = f"{Method.M3_PREFERENCE} or {Method.DETERMINISTIC}"
    if fp.semantic:  # schema 2.2 logs: the semantic step's answers are fast-path answers too
        fast = f"{Method.M3_PREFERENCE}, {Method.DETERMINISTIC} or {Method.SEMANTIC}"
    notes = [
        f"fast path = resolution_method {fast}; "
        f"`{Method.ESCALATED}` = failed L3b calls (schema 2.1 only; schema 2.0 cannot record them)",
        "scenario subset = decisions matching one of the scenario patterns; "
        "all records = every decision record",
    ]
    return View("Fast-path rate", cols, raw, display, notes, raw)


TESTS_COLS = ["test", "variables", "statistic", "pvalue", "n", "interpretation"]


def tests_view(pt: PaperTests) -> View:
    """Table 13 with the method (exact/asymptotic, SD convention) of each test."""
    raw: list[dict[str, Any]] = [
        {
            "test": r.test,
            "variables": r.variables,
            "statistic_name": r.statistic_name,
            "statistic": r.statistic,
            "pvalue": r.pvalue,
            "n": r.n,
            "method": r.method,
            "interpretation": r.interpretation,
            "low": r.low,
            "high": r.high,
        }
        for r in pt.rows
    ]
    display = [
        {
            **r,
            "statistic": (
                f"{r['statistic_name']} = {r['statistic']:.3f}".rstrip("0").rstrip(".")
                if r["statistic"] is not None and r["statistic_name"]
                else "–"
            ),
            "pvalue": pval(r["pvalue"]) or "–",
        }
        for r in raw
    ]
    notes = [f"{r.test} ({r.variables}): {r.method}" for r in pt.rows]
    return View(
        "Table 13 — statistical tests",
        TESTS_COLS,
        raw,
        display,
        notes,
        raw,
        csv_columns=[*TESTS_COLS, "method", "low", "high"],
    )


# ---------------------------------------------------------------- output


def markdown(view: View, heading: str = "###") -> str:
    """A View as a Markdown section: heading, table, notes as a list."""
    body = table_text(view.display, view.columns, Format.md)
    notes = "".join(f"- {n}\n" for n in view.notes)
    return f"{heading} {view.title}\n\n{body}\n{notes}"


def emit(view: View, fmt: Format) -> None:
    """Print a View in the requested format."""
    if fmt is Format.json:
        out(json_text(view.raw if view.json is None else view.json))
    elif fmt is Format.csv:
        cols = view.csv_columns or view.columns
        out(view.csv_text if view.csv_text is not None else table_text(view.raw, cols, fmt))
    elif fmt is Format.md:
        out(markdown(view))
    else:
        print_rows(view.display, view.columns, fmt, title=view.title)
        for n in view.notes:
            out(n)


DISCREPANCY_COLS = ["id", "where", "quantity", "paper", "logs", "status", "explanation"]


def discrepancies_view(checks: Sequence[Check]) -> View:
    """Paper versus logs: every check, differences first."""
    raw: list[dict[str, Any]] = [
        {
            "id": c.id,
            "where": c.where,
            "quantity": c.quantity,
            "paper": c.paper,
            "logs": c.logs,
            "status": c.status,
            "explanation": c.explanation,
        }
        for c in checks
    ]
    n_diff = sum(1 for c in checks if c.status == DIFFERS)
    notes = [
        f"{len(checks)} checks: {n_diff} differ, {len(checks) - n_diff} agree at the printed "
        "precision; the logs win — every table above is computed from them"
    ]
    return View("Paper versus logs", DISCREPANCY_COLS, raw, raw, notes, raw)


SWEEP_COLS = [
    "threshold",
    "min_frequency",
    "min_consistency",
    "promotions",
    "fast",
    "n",
    "rate",
    "subset_rate",
    "different_node",
    "escalated_from_l3a",
    "resolved_from_l3b",
]


def _sweep_raw(r: SweepRow) -> dict[str, Any]:
    return {
        "threshold": r.threshold,
        "min_frequency": r.min_frequency,
        "min_consistency": r.min_consistency,
        "promotions": r.promotions,
        "fast": r.fast,
        "n": r.n,
        "rate": r.rate,
        "subset_fast": r.subset_fast,
        "subset_n": r.subset_n,
        "subset_rate": r.subset_rate,
        "different_node": r.different_node,
        "escalated_from_l3a": r.escalated_from_l3a,
        "resolved_from_l3b": r.resolved_from_l3b,
    }


def sensitivity_views(s: Sensitivity) -> tuple[View, View]:
    """The threshold sweep (one row per threshold) and the promotion grid (pivoted for reading)."""
    b = s.baseline
    common = [
        f"baseline (logged digests, threshold {s.policy_threshold}): fast path {b.fast}/{b.n} "
        f"= {b.rate:.1%}; {b.different_node} decisions already resolve to a node other than the "
        "logged one (inputs the logs do not carry, e.g. the pre-v4.8 YOLO detections of Step 6)",
        "different_node: re-resolved at L3a to another node than logged; escalated_from_l3a / "
        "resolved_from_l3b: decisions that change path",
    ]
    if s.n_skipped:
        listed = (
            f"; the first and the last {len(s.skipped) // 2} listed" if s.skipped_not_listed else ""
        )
        common.append(f"{s.n_skipped} decisions not re-resolved (digest not found){listed}")
    t_raw = [_sweep_raw(r) for r in s.thresholds]
    t_disp = [
        {
            "threshold": f"{r.threshold:.2f}",
            "fast": r.fast,
            "n": r.n,
            "rate": f"{r.rate:.1%}",
            "subset_rate": f"{r.subset_fast}/{r.subset_n} = {r.subset_rate:.1%}",
            "different_node": r.different_node,
            "escalated_from_l3a": r.escalated_from_l3a,
            "resolved_from_l3b": r.resolved_from_l3b,
        }
        for r in s.thresholds
    ]
    t_cols = ["threshold", "fast", "n", "rate", "subset_rate", "different_node",
              "escalated_from_l3a", "resolved_from_l3b"]  # fmt: skip
    thresholds = View(
        "Sensitivity — Step-0 Jaccard threshold (logged digests)",
        t_cols,
        t_raw,
        t_disp,
        [*common, "digests: " + ", ".join(f"{k[:8]} = {v}" for k, v in sorted(s.digests.items()))],
        csv_columns=SWEEP_COLS,
    )
    p = s.policy_promotion
    cons = sorted({r.min_consistency for r in s.promotion if r.min_consistency is not None})
    freqs = sorted({r.min_frequency for r in s.promotion if r.min_frequency is not None})
    cell = {(r.min_frequency, r.min_consistency): r for r in s.promotion}
    p_disp = []
    for f in freqs:
        row: dict[str, Any] = {"min_frequency": f}
        for c in cons:
            r = cell[(f, c)]
            row[f"consistency ≥ {c:.1f}"] = f"{r.rate:.1%} ({r.promotions}p, Δ{r.different_node})"
        p_disp.append(row)
    promotion = View(
        "Sensitivity — promotion criteria (M3 re-extracted from these logs)",
        ["min_frequency", *(f"consistency ≥ {c:.1f}" for c in cons)],
        [_sweep_raw(r) for r in s.promotion],
        p_disp,
        [
            f"cell: fast-path rate over all {s.baseline.n} records (promotions in use, Δ decisions "
            f"resolving to another node than logged); min_l3b fixed at {p.min_l3b}, threshold "
            f"{s.policy_threshold}; policy setting: frequency {p.min_frequency}, consistency "
            f"{p.min_consistency}",
            *(
                [
                    "not re-derivable from these logs at the policy criteria (their evidence is "
                    "in sessions the logs do not hold): "
                    + "; ".join(f"{e.examples[0]!r} → {e.node_id}" for e in s.not_rederived)
                ]
                if s.not_rederived
                else []
            ),
        ],
        csv_columns=SWEEP_COLS,
    )
    return thresholds, promotion


def sensitivity_json(s: Sensitivity) -> dict[str, Any]:
    """`sasctl stats sensitivity --format json`."""
    return {
        "baseline": _sweep_raw(s.baseline),
        "thresholds": [_sweep_raw(r) for r in s.thresholds],
        "promotion": [_sweep_raw(r) for r in s.promotion],
        "policy": {
            "threshold": s.policy_threshold,
            "min_frequency": s.policy_promotion.min_frequency,
            "min_consistency": s.policy_promotion.min_consistency,
            "min_l3b": s.policy_promotion.min_l3b,
        },
        "digests": dict(sorted(s.digests.items())),
        "skipped": list(s.skipped),
        **({"skipped_not_listed": s.skipped_not_listed} if s.skipped_not_listed else {}),
        "not_rederived": [
            {"examples": list(e.examples), "node_id": e.node_id} for e in s.not_rederived
        ],
    }


def emit_sensitivity(s: Sensitivity, fmt: Format) -> None:
    """Print both sweeps (one JSON document with --format json)."""
    if s.warning:
        warn(s.warning)
    if fmt is Format.json:
        out(json_text(sensitivity_json(s)))
        return
    for view in sensitivity_views(s):
        emit(view, fmt)


RATES_COLS = ["quantity", "where", "k", "n", "rate", "ci95"]


def rates_view(rows: tuple[RateRow, ...]) -> View:
    """Every k/n rate with its exact 95% interval (JSON: numeric `low` and `high`)."""
    raw = [
        {"quantity": r.quantity, "where": r.where, "k": r.k, "n": r.n,
         "proportion": r.proportion, "low": r.low, "high": r.high}
        for r in rows
    ]  # fmt: skip
    display = [
        {**r, "rate": f"{r['k']}/{r['n']} = {r['proportion']:.1%}",
         "ci95": f"[{r['low']:.3f}, {r['high']:.3f}]"}
        for r in raw
    ]  # fmt: skip
    notes = ["ci95: Clopper–Pearson exact binomial interval (statsmodels, method='beta'), 95%"]
    return View(
        "Rates with exact 95% confidence intervals",
        RATES_COLS,
        raw,
        display,
        notes,
        raw,
        csv_columns=["quantity", "where", "k", "n", "proportion", "low", "high"],
    )


def report_tables(res: Results, sens: Sensitivity | None) -> dict[str, str]:
    """Every table of `stats report` as Markdown, by section (the report adds the figures)."""
    md = {
        "funnel": markdown(funnel_view(res.funnel), "##"),
        "fastpath": markdown(fastpath_view(res.fastpath), "##"),
    }
    if res.learning:
        md["learning"] = markdown(learning_view(res.learning), "##")
    if res.transfer:
        md["transfer"] = markdown(transfer_view(res.transfer), "##")
    if res.latency:
        md["latency"] = markdown(latency_view(res.latency), "##")
    if res.concurrent:
        md["concurrent"] = markdown(concurrent_view(res.concurrent), "##")
    if res.tests:
        md["tests"] = markdown(tests_view(res.tests), "##")
    md["rates"] = markdown(rates_view(rates(res)), "##")
    if sens is not None:
        t, p = sensitivity_views(sens)
        md["sensitivity"] = markdown(t, "###") + "\n" + markdown(p, "###") + "\n"
    return md
