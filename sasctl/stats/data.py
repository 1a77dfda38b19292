"""The classified decision frame every stats table starts from, and the selections that cut it."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

import polars as pl

from sasctl.audit import read_logs
from sasctl.env import Environment, default_env, load_env
from sasctl.errors import EmptySelection, UsageError, opt
from sasctl.extract.frame import USED
from sasctl.stats.scenarios import ScenarioSet, classify_frame, load_scenarios

ALL = "all"
# The options (by parameter name, see errors.opt) that set a selection's session and platform,
# named in the error a command prints when its selection is empty (so the message never names
# options the command lacks); the CLI spells them.
Flags = tuple[str, str | None]
SESSION_PLATFORM: Flags = (opt("session"), opt("platform"))
L3B_FLAGS: Flags = (opt("l3b_session"), opt("l3b_platform"))
L3A_FLAGS: Flags = (opt("l3a_session"), opt("l3a_platform"))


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


# The decision columns stats reads (besides the reader's context columns): the tables, tests,
# figures and checks, the resolver inputs of the sensitivity sweep (`replay.inputs`) and what
# its M3 re-extraction reads (`extract.frame.USED`). The reader parses only these: a fleet's
# logs carry kilobytes of scene text and checks per decision that no statistic looks at.
COLUMNS = frozenset(
    {
        "allowed",
        "confirmed",
        "instruction",
        "nav_outcome",
        "node_id",
        "perception_admitted",
        "platform_id",
        "resolution_method",
        "resolve_ms",
        "start_x",
        "start_y",
        "start_yaw",
        "timestamp",
        "vlm_ms",
        "xy_error_m",
        *USED,
    }
)


def analyse(
    paths: Iterable[str | Path],
    scenarios_path: Path | None = None,
    env_dir: Path | None = None,
) -> Analysis:
    """Read the audit logs once and classify every decision against the scenario patterns."""
    log = read_logs(paths, COLUMNS)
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
    options: Flags = field(default=SESSION_PLATFORM, compare=False)  # who sets it

    @classmethod
    def of(cls, spec: dict[str, str], options: Flags = SESSION_PLATFORM) -> Selection:
        """A selection from a protocol entry of the scenario file, set by `options`."""
        return cls(
            spec.get("session"),
            spec.get("platform"),
            spec.get("scenario"),
            spec.get("method"),
            options=options,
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
    session_flag, platform_flag = sel.options
    choose = f"{session_flag}/{platform_flag}" if platform_flag else session_flag
    raise EmptySelection(
        f"{what}: no decisions match ({sel.describe()}); the logs hold sessions "
        f"{', '.join(a.sessions)} and platforms {', '.join(platforms)} "
        f"({_pairs(a.decisions)}); choose with {choose} (or `all`){_hint(a, sel)}"
    )


def _pairs(frame: pl.DataFrame) -> str:
    """`c_logs/xplorer-c: 7, b_logs/xplorer-b: 2`: decisions per session and platform."""
    per = frame.group_by("session_group", "platform_id").len().sort("session_group", "platform_id")
    return ", ".join(f"{s}/{p}: {n}" for s, p, n in per.iter_rows())


def _hint(a: Analysis, sel: Selection) -> str:
    """Name the session to pass when only the session filter fails and one session fits.

    Only a suggestion: picking that session silently could mix up robots or runs the user
    did not mean, so the command still fails until the option is given.
    """
    if sel.session is None:
        return ""
    fits = replace(sel, session=None).apply(a.decisions)["session_group"].unique().drop_nulls()
    if fits.len() != 1:
        return ""
    return f"; these logs fit only with {sel.options[0]} {fits[0]}"


@dataclass(frozen=True, slots=True)
class Sides:
    """Command-line overrides of the two selections the L3b-versus-L3a commands compare.

    The L3b side starts from the scenario file's `learning` protocol entry, the L3a side from
    its `transfer` entry; None keeps the protocol value and `all` drops that filter. This is
    what lets `latency`, `tests` and the report run on logs outside `session_*` folders.
    """

    l3b_session: str | None = None
    l3b_platform: str | None = None
    l3a_session: str | None = None
    l3a_platform: str | None = None

    def selections(self, scenarios: ScenarioSet) -> tuple[Selection, Selection]:
        """The L3b (learning) and L3a (transfer) selections with these overrides applied."""
        learn = Selection.of(scenarios.selection("learning"), L3B_FLAGS)
        xfer = Selection.of(scenarios.selection("transfer"), L3A_FLAGS)
        return (
            learn.override(session=self.l3b_session, platform=self.l3b_platform),
            xfer.override(session=self.l3a_session, platform=self.l3a_platform),
        )
