"""The values extraction works with: its options and the in-memory snapshot M1..M5."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import polars as pl

from sasctl.env import Promotion
from sasctl.env.model import tunable_problems
from sasctl.errors import UsageError, opt


@dataclass(frozen=True, slots=True)
class ExtractOptions:
    """What to extract. `platforms=None`: no per-platform M1 breakdown, M4 for every platform."""

    promotion: Promotion = field(default_factory=Promotion)
    platforms: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Memory:
    """One snapshot of the five memory categories; M5 stays a frame (one row per decision)."""

    m1: list[dict[str, Any]]
    m2: list[dict[str, Any]]
    m3: list[dict[str, Any]]
    m4: dict[str, dict[str, Any]]  # platform -> capability record, sorted by platform
    m5: pl.DataFrame
    warnings: tuple[str, ...] = field(default=())

    def counts(self) -> dict[str, int]:
        """Records per category (M4: platforms)."""
        return {
            "M1": len(self.m1),
            "M2": len(self.m2),
            "M3": len(self.m3),
            "M4": len(self.m4),
            "M5": self.m5.height,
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
