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


@dataclass(frozen=True)
class RowEvidence:
    """The records of one printed row; `cells` overrides them for some columns."""

    records: pl.DataFrame
    cells: Mapping[str, pl.DataFrame] = field(default_factory=dict)
    what: str = ""  # how the records were chosen, when it is not the row itself

    def of(self, column: str) -> pl.DataFrame:
        """The records behind one cell of the row."""
        return self.cells.get(column, self.records)


def _with(frame: pl.DataFrame, column: str) -> pl.DataFrame:
    """The records that gave a sample its values (a null is no value)."""
    return frame.filter(pl.col(column).is_not_null())


def _records(a: Analysis, keys: list[tuple[str, int]]) -> pl.DataFrame:
    wanted = pl.DataFrame(keys, schema={"file": pl.String, "line": pl.Int64}, orient="row")
    return a.decisions.join(wanted, on=["file", "line"], how="semi")


def _funnel(a: Analysis) -> list[RowEvidence]:
    return [
        RowEvidence(g, {s: g.filter(pl.col("session_group") == s) for s in a.sessions})
        for _, _, g in tables.funnel_groups(a)
    ]


def _learning(res: Results) -> list[RowEvidence]:
    if res.learning is None:
        return []
    a = res.analysis
    rows = [RowEvidence(_records(a, [(r.file, r.line)])) for r in res.learning.rows]
    every = _records(a, [(r.file, r.line) for r in res.learning.rows])
    return [*rows, RowEvidence(every, {"vlm_ms": _with(every, "vlm_ms")})]  # the Summary row


def _transfer(res: Results) -> list[RowEvidence]:
    if res.transfer is None:
        return []
    d = res.transfer.selection.apply(res.analysis.decisions)
    return [
        RowEvidence(g, {c: _with(g, "resolve_ms") for c in ("resolve_ms_mean", "resolve_ms_sd")})
        for _, _, g in tables.transfer_groups(res.analysis, d)
    ]


def _sample(a: Analysis, sel: Selection, column: str) -> pl.DataFrame:
    return _with(sel.apply(a.decisions), column)


def _latency(res: Results) -> list[RowEvidence]:
    lat = res.latency
    if lat is None:
        return []
    a = res.analysis
    l3b = _sample(a, lat.l3b.selection, lat.l3b.column)
    l3a = _sample(a, lat.l3a.selection, lat.l3a.column)
    both = pl.concat([l3b, l3a])
    return [RowEvidence(l3b, {"speedup": both}), RowEvidence(l3a)]


def _concurrent(res: Results) -> list[RowEvidence]:
    if res.concurrent is None:
        return []
    a = res.analysis
    return [
        RowEvidence(_records(a, [(h.file, h.line) for h in pair.decisions]))
        for pair in res.concurrent.pairs
    ]


def _tests(res: Results) -> list[RowEvidence]:
    if res.tests is None:
        return []
    a = res.analysis
    on_b = tables.replace_subset(res.xfer).apply(a.decisions)
    m3 = on_b.filter(pl.col("resolution_method") == tables.M3)
    det = on_b.filter(pl.col("resolution_method") == tables.DET)
    vlm = _sample(a, res.learn, "vlm_ms")
    m3_ms = _with(m3, "resolve_ms")
    det_ms = _with(det, "resolve_ms")
    timing = pl.concat([vlm, m3_ms])
    resolve = pl.concat([det_ms, m3_ms])
    samples = {
        "cp": m3,
        "mwu": timing,
        "mwu_exact": timing,
        "rb": timing,
        "d": timing,
        "sw_m3": m3_ms,
        "sw_det": det_ms,
        "sw_vlm": vlm,
        "fisher": pl.concat([m3, det]),
        "mwu_det": resolve,
        "mwu_det_exact": resolve,
        "rb_det": resolve,
    }
    return [RowEvidence(samples[r.key]) for r in res.tests.rows]


def _rates(res: Results, per: Mapping[str, list[RowEvidence]]) -> list[RowEvidence]:
    """In `rates._counts` order: fast-path rows, Table 10's summary, two per Table 11 row."""
    out = [e for r, e in zip(res.fastpath.rows, per["fastpath"], strict=True) if r.n > 0]
    if res.learning is not None and res.learning.rows:
        out.append(per["learning"][-1])
    if res.transfer is not None:
        for r, e in zip(res.transfer.rows, per["transfer"], strict=True):
            out += [e, e] if r.n > 0 else []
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
    return RowEvidence(a.decisions, what=f"all {a.decisions.height} decision records read")
