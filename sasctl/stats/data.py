"""The classified decision frame every stats table starts from, and the selections that cut it."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

import polars as pl

from sasctl.audit import read_logs
from sasctl.env import Environment, default_env, load_env
from sasctl.errors import UsageError
from sasctl.stats.scenarios import ScenarioSet, classify_frame, load_scenarios

ALL = "all"


@dataclass(frozen=True)
class Analysis:
    """Decisions (with scenario columns), startups, the scenario set and the environment."""

    files: tuple[Path, ...]
    decisions: pl.DataFrame
    startups: pl.DataFrame
    scenarios: ScenarioSet
    env: Environment
    issues: tuple[str, ...] = field(default=())

    @property
    def sessions(self) -> tuple[str, ...]:
        """The session groups present, sorted."""
        return tuple(sorted(self.decisions["session_group"].unique().drop_nulls().to_list()))

    def target_label(self, node_id: int | None) -> str:
        """`9 (radiator_main)`: the node and the first POI it hosts (else the node's name)."""
        if node_id is None:
            return ""
        for p in self.env.pois:
            if p.nearest_node_id == node_id:
                return f"{node_id} ({p.obj_id})"
        node = self.env.nodes.get(node_id)
        return f"{node_id} ({node.name})" if node else str(node_id)


def analyse(
    paths: Iterable[str | Path],
    scenarios_path: Path | None = None,
    env_dir: Path | None = None,
) -> Analysis:
    """Read the audit logs once and classify every decision against the scenario patterns."""
    log = read_logs(paths)
    if log.decisions.height == 0:
        raise UsageError(
            "no decision records in the given audit logs "
            f"({len(log.files)} files read); point sasctl stats at audit JSONL files"
        )
    scenarios = load_scenarios(scenarios_path)
    env = default_env() if env_dir is None else load_env(env_dir)
    frame = classify_frame(log.decisions, scenarios, env)
    issues = tuple(f"{i.file}:{i.line}: {i.message}" for i in log.issues)
    return Analysis(tuple(log.files), frame, log.startups, scenarios, env, issues)


@dataclass(frozen=True, slots=True)
class Selection:
    """Which decisions a table uses: session group, platform, scenario, method (None = any)."""

    session: str | None = None
    platform: str | None = None
    scenario: str | None = None
    method: str | None = None
    subset: bool = False  # True: only decisions classified into a scenario

    @classmethod
    def of(cls, spec: dict[str, str]) -> Selection:
        """A selection from a protocol entry of the scenario file."""
        return cls(
            spec.get("session"), spec.get("platform"), spec.get("scenario"), spec.get("method")
        )

    def override(self, **changes: str | None) -> Selection:
        """Replace fields given on the command line; `all` clears one, None keeps it."""
        kept = {k: (None if v == ALL else v) for k, v in changes.items() if v is not None}
        return replace(self, **kept)  # type: ignore[arg-type]

    def apply(self, frame: pl.DataFrame) -> pl.DataFrame:
        """The rows of `frame` this selection keeps."""
        cond = pl.lit(True)
        for col, value in (
            ("session_group", self.session),
            ("platform_id", self.platform),
            ("scenario", self.scenario),
            ("resolution_method", self.method),
        ):
            if value is not None:
                cond = cond & (pl.col(col) == value)
        if self.subset:
            cond = cond & pl.col("scenario").is_not_null()
        return frame.filter(cond)

    def describe(self) -> str:
        """`session_b, xplorer-b, scenario subset`: the denominator in words."""
        parts = [
            self.session or "all sessions",
            self.platform or "all platforms",
        ]
        if self.scenario:
            parts.append(f"scenario {self.scenario}")
        elif self.subset:
            parts.append("scenario subset")
        if self.method:
            parts.append(self.method)
        return ", ".join(parts)


def pick(a: Analysis, sel: Selection, what: str) -> pl.DataFrame:
    """Apply a selection; an empty result is a UsageError that says what the logs do contain."""
    rows = sel.apply(a.decisions)
    if rows.height:
        return rows
    platforms = sorted(a.decisions["platform_id"].unique().drop_nulls().to_list())
    raise UsageError(
        f"{what}: no decisions match ({sel.describe()}); the logs hold sessions "
        f"{', '.join(a.sessions)} and platforms {', '.join(platforms)}; "
        "choose with --session/--platform (or `all`)"
    )
