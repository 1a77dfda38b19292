"""The decision records behind every number of the report's tables, row by row.

For each table of `stats report` (keyed like `views.stats.report_tables`), one RowEvidence per
printed row, in the printed order: the records the row's numbers were computed from, and for
the columns computed from a part of them (the funnel's per-session counts, the latency
speed-up) that part. The groups come from the same functions the tables are computed with
(`tables.funnel_groups`, `fastpath_scopes`, `transfer_groups`, the selections and samples of
the tests), so a link cannot point at other records than the number was made of. The HTML
report turns each into a list of file:line links (stats/html.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import polars as pl

from sasctl.stats import tables
from sasctl.stats.data import Analysis, Selection
from sasctl.stats.results import Results

ALL = pl.lit(True)


@dataclass(frozen=True)
class RowEvidence:
    """The records of one printed row, as a filter of the decisions; `cells` overrides it for
    some columns. Filters, not frames: a fleet's row can stand for millions of records, and the
    page lists a bounded number of them (stats/html.py)."""

    records: pl.Expr
    cells: Mapping[str, pl.Expr] = field(default_factory=dict)
    what: str = ""  # how the records were chosen, when it is not the row itself

    def of(self, column: str) -> pl.Expr:
        """The records behind one cell of the row."""
        return self.cells.get(column, self.records)


def _with(where: pl.Expr, column: str) -> pl.Expr:
    """The records that gave a sample its values (a null is no value)."""
    return where & pl.col(column).is_not_null()


def _where(sel: Selection) -> pl.Expr:
    return sel.where()


def _records(keys: list[tuple[str, int]]) -> pl.Expr:
    """The records at these file:line keys."""
    cond = pl.lit(False)
    for f, n in sorted(set(keys)):
        cond = cond | ((pl.col("file") == f) & (pl.col("line") == n))
    return cond


def _funnel(a: Analysis) -> list[RowEvidence]:
    groups = tables.funnel_groups(a, tables.funnel_counts(a))
    return [
        RowEvidence(g, {s: g & (pl.col("session_group") == s) for s in a.sessions})
        for _, _, g in groups
    ]


def _learning(res: Results) -> list[RowEvidence]:
    if res.learning is None:
        return []
    le = res.learning
    rows = [RowEvidence(_records([(r.file, r.line)])) for r in le.rows]
    # The Summary row: the whole selection (every row of it, listed or not).
    every = _where(le.selection)
    return [*rows, RowEvidence(every, {"vlm_ms": _with(every, "vlm_ms")})]


def _transfer(res: Results) -> list[RowEvidence]:
    if res.transfer is None:
        return []
    d = _where(res.transfer.selection)
    counts = tables._counts(res.analysis.decisions.filter(d), *tables.TRANSFER_KEYS)
    out = []
    for _, _, g in tables.transfer_groups(res.analysis, counts):
        rows = d & g
        cells = {c: _with(rows, "resolve_ms") for c in ("resolve_ms_mean", "resolve_ms_sd")}
        out.append(RowEvidence(rows, cells))
    return out


def _latency(res: Results) -> list[RowEvidence]:
    lat = res.latency
    if lat is None:
        return []
    l3b = _with(_where(lat.l3b.selection), lat.l3b.column)
    l3a = _with(_where(lat.l3a.selection), lat.l3a.column)
    return [RowEvidence(l3b, {"speedup": l3b | l3a}), RowEvidence(l3a)]


def _concurrent(res: Results) -> list[RowEvidence]:
    if res.concurrent is None:
        return []
    return [
        RowEvidence(_records([(h.file, h.line) for h in pair.decisions]))
        for pair in res.concurrent.pairs
    ]


def _tests(res: Results) -> list[RowEvidence]:
    if res.tests is None:
        return []
    on_b = _where(tables.replace_subset(res.xfer))
    m3 = on_b & (pl.col("resolution_method") == tables.M3)
    det = on_b & (pl.col("resolution_method") == tables.DET)
    vlm = _with(_where(res.learn), "vlm_ms")
    m3_ms = _with(m3, "resolve_ms")
    det_ms = _with(det, "resolve_ms")
    timing = vlm | m3_ms
    resolve = det_ms | m3_ms
    samples = {
        "cp": m3,
        "mwu": timing,
        "mwu_exact": timing,
        "rb": timing,
        "d": timing,
        "sw_m3": m3_ms,
        "sw_det": det_ms,
        "sw_vlm": vlm,
        "fisher": m3 | det,
        "mwu_det": resolve,
        "mwu_det_exact": resolve,
        "rb_det": resolve,
    }
    return [RowEvidence(samples[r.key]) for r in res.tests.rows]


def _rates(res: Results, per: Mapping[str, list[RowEvidence]]) -> list[RowEvidence]:
    """In `rates._counts` order: fast-path rows, Table 10's summary, two per Table 11 row, two
    per answer row (the answers among the decisions; those the confirmation gave a verdict on)."""
    out = [e for r, e in zip(res.fastpath.rows, per["fastpath"], strict=True) if r.n > 0]
    if res.learning is not None and res.learning.rows:
        out.append(per["learning"][-1])
    if res.transfer is not None:
        for r, e in zip(res.transfer.rows, per["transfer"], strict=True):
            out += [e, e] if r.n > 0 else []
    scopes = tables.answer_scopes(res.analysis, res.answers)
    for row, (session, found) in zip(res.answers, scopes, strict=True):
        out.append(RowEvidence(session, {"k": found}))
        if row.checked > 0:
            out.append(RowEvidence(found & tables.CHECKED, {"k": found & tables.CONFIRMED}))
    return out


def table_evidence(res: Results) -> dict[str, list[RowEvidence]]:
    """Per report table, the records behind each printed row (see the module docstring)."""
    a = res.analysis
    per: dict[str, list[RowEvidence]] = {
        "funnel": _funnel(a),
        "fastpath": [RowEvidence(g) for _, _, g in tables.fastpath_scopes(a)],
        "learning": _learning(res),
        "transfer": _transfer(res),
        "latency": _latency(res),
        "concurrent": _concurrent(res),
        "tests": _tests(res),
    }
    per["rates"] = _rates(res, per)
    return per


def read_evidence(a: Analysis) -> RowEvidence:
    """Every decision record read: for numbers whose computation keeps no narrower subset (the
    paper-versus-logs checks, the sensitivity sweeps), said as such where it is listed."""
    return RowEvidence(ALL, what=f"all {a.height} decision records read")
