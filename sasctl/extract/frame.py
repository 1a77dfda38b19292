"""The decision frame as the extractors want it: the columns they use, as a lazy plan.

The extractors build lazy queries over it and collect them with polars' streaming engine, so
the same code serves a frame read from JSONL logs (`frame.lazy()`) and an exported parquet
dataset that never fits in memory (a scan, `audit.dataset.scan_decisions`). Nothing relies on
the row order of the input: where order matters (first appearance, the last method, M5's
order) it is ORDER, time then file and line, spelled out.
"""

from __future__ import annotations

from collections.abc import Sequence

import polars as pl

UNKNOWN_PLATFORM = "unknown"

# Every column any extractor reads; the reader documents them (sasctl/audit/columns.py).
USED = [
    "file",
    "line",
    "session_id",
    "platform_id",
    "seq",
    "timestamp",
    "instruction",
    "resolution_method",
    "node_id",
    "node_name",
    "nav_outcome",
    "reroute_count",
    "allowed",
    "vlm_ms",
    "nav_total_s",
    "confirmation_method",
    "signature_type",
    "confirmed",
    "confirmation_confidence",
    "scene_context",
    "confirmation_parse_status",
    "vlm_parse_status",
    "identified_objects",
]


# Time order of decisions (M5's order; "first seen" and "last" mean in this order).
ORDER = ["timestamp", "file", "line"]
Frame = pl.DataFrame | pl.LazyFrame


def prepare(decisions: Frame, keep: Sequence[str] = ()) -> pl.LazyFrame:
    """Used columns (and `keep`), `platform` (null -> "unknown"), lazily, in no particular order."""
    return (
        decisions.lazy()
        .select(*USED, *keep)
        .with_columns(platform=pl.col("platform_id").fill_null(UNKNOWN_PLATFORM))
    )


def in_order(column: str) -> pl.Expr:
    """`column` in time order (ORDER; null times last), e.g. inside a group-by aggregation."""
    return pl.col(column).sort_by(ORDER, nulls_last=True)


SCALE = 1_000_000  # millionths


def micros(values: pl.Expr) -> pl.Expr:
    """`values` as whole millionths (Int64). A float sum depends on the order rows arrive in (a
    dataset's partitions, the streaming engine's threads); a sum of these does not, so the same
    decisions always give the same mean (`mean_of`)."""
    return (values * SCALE).round().cast(pl.Int64)


def mean_of(total_micros: int | None, n: int) -> float | None:
    """The mean from a sum of `micros` and a count (None for no values). Seconds first, then the
    division, in Python: the float a plain sum of such values gives (the goldens' polars mean)."""
    if not n or total_micros is None:
        return None
    return total_micros / SCALE / n


def at_end(plan: pl.LazyFrame, keys: Sequence[str], last: bool = False) -> pl.LazyFrame:
    """The first (or last) row of each `keys` group in time order (ORDER, null times last).

    What `in_order(c).first()` inside a group-by gives, without sorting inside the group-by
    (which makes the streaming engine collect every row's sort columns first): the extreme time
    per group is a streaming aggregate, the rows at it are found by a join, and only those few
    candidates are ordered by file and line.
    """
    ts = pl.col("timestamp")
    ends = plan.group_by(keys).agg(_t=ts.max() if last else ts.min(), _undated=ts.is_null().any())
    # With null times last, the last row of a group with an undated row is undated, and the
    # first row of a group is undated only when every row is.
    t, undated = pl.col("_t"), pl.col("_undated")
    if last:
        hit = (undated & ts.is_null()) | (~undated & (ts == t))
    else:
        hit = (ts.is_null() & t.is_null()) | (ts == t)
    candidates = plan.join(ends, on=list(keys)).filter(hit).drop("_t", "_undated")
    ordered = candidates.sort([*keys, "file", "line"], nulls_last=True)
    grouped = ordered.group_by(keys, maintain_order=True)
    return grouped.last() if last else grouped.first()


def collect(*plans: pl.LazyFrame) -> list[pl.DataFrame]:
    """Run plans together on the streaming engine (one scan of a dataset serves them all)."""
    return pl.collect_all(list(plans), engine="streaming")


def collect_one(plan: pl.LazyFrame) -> pl.DataFrame:
    """One plan on the streaming engine."""
    return plan.collect(engine="streaming")


def distinct(plan: pl.LazyFrame, column: str) -> Sequence[str]:
    """The distinct non-null values of a string column (for a Python function mapped over them)."""
    values = collect_one(plan.select(pl.col(column).drop_nulls().unique().sort()))
    return values[column].to_list()


def rounded(value: float | None, digits: int = 2) -> float | None:
    """Round for the memory files (the published files carry two decimals); None stays None."""
    return None if value is None else round(value, digits)
