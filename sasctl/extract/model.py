"""The values extraction works with: its options and the one in-memory snapshot M1..M5.

`extract` computes a Memory, `write.write_memory` stores it, `read.read_memory` loads it back,
and the digest compiles from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import polars as pl

from sasctl.env import Promotion
from sasctl.env.model import tunable_problems
from sasctl.errors import UsageError, opt
from sasctl.extract.files import M5_JOIN_KEYS
from sasctl.extract.frame import collect_one
from sasctl.extract.lazy import LazyTasks
from sasctl.extract.m5 import in_time_order


def published(m5: pl.DataFrame) -> pl.DataFrame:
    """M5 rows as the published JSONL has them: without the parquet's join keys."""
    return m5.drop(M5_JOIN_KEYS, strict=False)


@dataclass(frozen=True, slots=True)
class ExtractOptions:
    """What to extract. `platforms=None`: no per-platform M1 breakdown, M4 for every platform."""

    promotion: Promotion = field(default_factory=Promotion)
    platforms: tuple[str, ...] | None = None


@dataclass(frozen=True)
class TaskStats:
    """What the digest needs from M5: task count, confirmed count, latest timestamp."""

    total: int
    confirmed: int
    latest: float | None


@dataclass(frozen=True)
class Memory:
    """One snapshot of the five memory categories; M5 stays a frame (one row per decision)."""

    m1: list[dict[str, Any]]
    m2: list[dict[str, Any]]
    m3: list[dict[str, Any]]
    m4: dict[str, dict[str, Any]]  # platform -> capability record, sorted by platform
    m5: pl.DataFrame | LazyTasks  # lazy: a dataset's history, written day by day
    warnings: tuple[str, ...] = field(default=())

    def tasks(self) -> TaskStats:
        """What the digest needs from M5: task count, confirmed count, latest timestamp."""
        m5 = self.m5
        if isinstance(m5, LazyTasks):
            total, confirmed, latest = collect_one(
                m5.m5().select(
                    pl.len(), pl.col("confirmed").eq_missing(True).sum(), pl.col("timestamp").max()
                )
            ).row(0)
            return TaskStats(total, confirmed, latest)
        if m5.height == 0:
            return TaskStats(0, 0, None)
        confirmed = int(m5["confirmed"].eq_missing(True).sum()) if "confirmed" in m5.columns else 0
        latest = m5["timestamp"].max() if "timestamp" in m5.columns else None
        return TaskStats(m5.height, confirmed, None if latest is None else float(latest))  # type: ignore[arg-type]

    def published_m5(self) -> pl.DataFrame:
        """M5 as the published JSONL has it, in memory (a lazy M5 is collected whole)."""
        m5 = self.m5 if isinstance(self.m5, pl.DataFrame) else in_time_order(self.m5.m5())
        return published(m5)

    def counts(self) -> dict[str, int]:
        """Records per category (M4: platforms)."""
        return {
            "M1": len(self.m1),
            "M2": len(self.m2),
            "M3": len(self.m3),
            "M4": len(self.m4),
            "M5": self.m5.height() if isinstance(self.m5, LazyTasks) else self.m5.height,
            "promotions": sum(1 for r in self.m3 if r["ready_for_l3a_promotion"]),
        }


def options_from(
    base: Promotion,
    platforms: str | None = None,
    min_frequency: int | None = None,
    min_consistency: float | None = None,
    min_l3b: int | None = None,
) -> ExtractOptions:
    """Options from the command line: `--platforms a,b`, overrides of the policy's criteria."""
    names: tuple[str, ...] | None = None
    if platforms is not None:
        names = tuple(sorted({p.strip() for p in platforms.split(",") if p.strip()}))
        if not names:
            raise UsageError(
                f"{opt('platforms')}: give platform ids separated by commas, e.g. xplorer-b"
            )
    promotion = Promotion(
        min_frequency=base.min_frequency if min_frequency is None else min_frequency,
        min_consistency=base.min_consistency if min_consistency is None else min_consistency,
        min_l3b=base.min_l3b if min_l3b is None else min_l3b,
    )
    for name, problem in tunable_problems(promotion):
        raise UsageError(f"{opt(name)} {problem}")
    return ExtractOptions(promotion=promotion, platforms=names)
