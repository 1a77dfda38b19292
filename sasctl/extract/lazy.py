"""M5 of a dataset that does not fit in memory: a lazy plan, materialised one UTC day at a time.

M5 is one row per decision in time order, so it is the one output as large as the input. The
other categories are aggregations (M1-M4 collect small results); M5 is written day by day:
an exported dataset is partitioned by `date`, so each day is a scan of that day's parts only,
sorted on its own, and the days in order are the whole history in order. Peak memory is then
the largest day, not the fleet's history.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import polars as pl

from sasctl.audit.dataset import DAY, NULL_PARTITION
from sasctl.errors import DatasetError, located
from sasctl.extract.frame import collect_one, distinct
from sasctl.extract.m5 import extract_m5, in_time_order


@dataclass(frozen=True)
class LazyTasks:
    """M5 as a plan over the prepared decisions (with their `date` column), never collected."""

    plan: pl.LazyFrame

    def m5(self) -> pl.LazyFrame:
        """The whole M5 plan, unordered (for aggregates: counts, the latest time)."""
        return extract_m5(self.plan)

    def height(self) -> int:
        """Rows M5 has (from the parquet footers when nothing filters them)."""
        return int(collect_one(self.plan.select(pl.len())).item())

    def empty(self) -> pl.DataFrame:
        """M5 with no rows, with its column types (what an empty history writes)."""
        return collect_one(self.m5().limit(0))

    def days(self) -> Iterator[pl.DataFrame]:
        """M5 rows one UTC day at a time, each in time order, the days in order (null last).

        A row whose time lies before an earlier day's rows is in the wrong partition (a
        dataset not written by `sasctl export`): refused, since M5's order would be wrong.
        """
        latest: float | None = None
        for day in [*distinct(self.plan, DAY), None]:
            where = pl.col(DAY).is_null() if day is None else pl.col(DAY) == day
            rows = in_time_order(extract_m5(self.plan.filter(where)))
            if rows.height == 0:
                continue
            ts = pl.col("timestamp")
            # A dated row needs a time not before the earlier days'; an undated one, no time.
            wrong = ts.is_null() if latest is None else ts.is_null() | (ts < latest)
            wrong = ts.is_not_null() if day is None else wrong
            early = rows.filter(wrong)
            if early.height:
                r = early.row(0, named=True)
                raise DatasetError(
                    located(
                        r["file"],
                        f"in partition date={day or NULL_PARTITION}, out of time order "
                        "(not a dataset sasctl export wrote)",
                        r["line"],
                        "timestamp",
                    )
                )
            top = rows["timestamp"].max()
            if isinstance(top, float):
                latest = top
            yield rows
