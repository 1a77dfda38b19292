"""The values extraction works with: its options and the in-memory snapshot M1..M5."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import polars as pl

from sasctl.env import Promotion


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
