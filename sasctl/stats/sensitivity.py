"""Sensitivity (beyond the paper): how the fast path moves with the Step-0 threshold and the
promotion criteria, using the real resolver and the real extractor — neither is reimplemented.

Threshold sweep: every logged decision is re-resolved (`sasctl.resolve.resolver.Resolver`) with
the digest its startup loaded (found by MD5 in the digest directory; a start that loaded 0
associations re-resolves with no memory), its logged start pose and the swept Jaccard threshold.

Promotion sweep: M3 is re-extracted from the same logs (`sasctl.extract.m3.extract_m3`) under each
(min_frequency, min_consistency) pair; its promoted records become the only Step-0 preferences and
every decision is re-resolved at the policy threshold. The public logs do not contain the seed
sessions that promoted S1, S2 and S3old, so this sweep asks what these logs alone would teach.

Per setting: the fast-path rate (all records and the scenario subset) and the decisions that would
resolve to a different node than the logged one, with the escalation flips in both directions.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from sasctl.digest.compile import promotions
from sasctl.digest.load import LoadedDigest, PromotionEntry, load_digest, startup_memory_empty
from sasctl.env import Poi, Pose, Promotion
from sasctl.errors import UsageError, opt
from sasctl.extract.frame import collect_one
from sasctl.extract.m3 import extract_m3
from sasctl.progress import track
from sasctl.replay.inputs import LoggedInput, digests_by_md5, logged_input
from sasctl.resolve.resolver import Resolver
from sasctl.stats.data import Analysis
from sasctl.stats.scenarios import FAST_PATH_METHODS

THRESHOLDS = tuple(round(0.3 + 0.05 * i, 2) for i in range(13))  # 0.30 … 0.90
FREQUENCIES = tuple(range(1, 11))  # 1 … 10
CONSISTENCIES = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


@dataclass(frozen=True, slots=True)
class Tally:
    """Counts over logged decisions that share one resolver input."""

    n: int
    subset: int  # in the scenario subset
    was_fast: int  # logged on the fast path
    nodes: dict[int | None, int]  # logged node_id -> decisions

    @classmethod
    def of(cls, parts: Sequence[Tally]) -> Tally:
        """The sum of some tallies."""
        nodes: Counter[int | None] = Counter()
        for t in parts:
            nodes.update(t.nodes)
        return cls(
            sum(t.n for t in parts),
            sum(t.subset for t in parts),
            sum(t.was_fast for t in parts),
            dict(nodes),
        )


@dataclass(frozen=True, slots=True)
class Case:
    """Logged decisions with one instruction, digest and admitted object set.

    A fleet repeats a few instructions from many poses; only Step 6 reads the pose, so each case
    is resolved once per setting, and again per distinct start position only when that first
    answer says Step 6 wanted one (`Resolution.wanted_pose`)."""

    instruction: str
    digest: str | None  # md5 of the digest to use; None = no memory
    objects: tuple[Poi, ...]  # live objects a v4.8 record's filter admitted
    total: Tally
    at: tuple[tuple[Pose | None, Tally], ...]  # per distinct start position (x, y)


@dataclass(frozen=True, slots=True)
class SweepRow:
    """The outcome of re-resolving every case under one setting."""

    threshold: float
    min_frequency: int | None
    min_consistency: float | None
    promotions: int
    n: int
    fast: int
    subset_n: int
    subset_fast: int
    different_node: int
    escalated_from_l3a: int
    resolved_from_l3b: int

    @property
    def rate(self) -> float:
        """Fast-path share of all re-resolved records."""
        return self.fast / self.n if self.n else 0.0

    @property
    def subset_rate(self) -> float:
        """Fast-path share of the scenario subset."""
        return self.subset_fast / self.subset_n if self.subset_n else 0.0


@dataclass(frozen=True)
class Sensitivity:
    """Both sweeps, the logged-setting baseline and what could not be re-resolved."""

    thresholds: tuple[SweepRow, ...]
    promotion: tuple[SweepRow, ...]
    baseline: SweepRow
    policy_threshold: float
    policy_promotion: Promotion
    digests: dict[str, str]
    skipped: tuple[str, ...]
    # Promotions of the loaded digests that M3 re-extracted at the policy criteria lacks.
    not_rederived: tuple[PromotionEntry, ...] = ()
    # One line for stderr when decisions were skipped: the sweep then covers a smaller n.
    warning: str | None = None


# The frame columns the sweep reads: what `logged_input` turns into the resolver's input, and the
# logged answer each re-resolution is compared with.
_INPUT = (
    "instruction",
    "memory_digest_hash",
    "m3_preferences_count",
    "memory_status",
    "perception_admitted",
    "start_x",
    "start_y",
)
_LOGGED = ("resolution_method", "node_id", "in_subset")


def _cases(a: Analysis, found: dict[str, Path]) -> tuple[list[Case], list[str], set[str]]:
    # The startup columns decide the digest; there are as few distinct ones as startups.
    memory = ["memory_digest_hash", "m3_preferences_count", "memory_status"]
    d = a.decisions.select(
        "file", "line", *_INPUT, *_LOGGED[:2], pl.col("scenario").is_not_null().alias("in_subset")
    )
    governing = collect_one(d.select(memory).unique())
    digest = [None if startup_memory_empty(*k) else k[0] for k in governing.iter_rows()]
    governing = governing.with_columns(pl.Series("digest", digest, dtype=pl.String))
    absent_at = governing.filter(
        pl.col("digest").is_not_null() & ~pl.col("digest").is_in(list(found))
    )
    # Only the rows of absent digests are joined (to name them); the rest is grouped as it is.
    absent_rows = collect_one(
        d.filter(pl.col("memory_digest_hash").is_in(absent_at["digest"].to_list()))
        .join(absent_at.lazy(), on=memory, how="inner", nulls_equal=True)
        .sort("file", "line")
    )
    skipped = [
        f"{f}:{line}: digest {md5} is not in the digest directory"
        for f, line, md5 in absent_rows.select("file", "line", "digest").iter_rows()
    ]
    absent = set(absent_at["digest"].to_list())
    # One row per distinct input and logged answer; yaw is not part of it (no step reads it).
    groups = collect_one(d.group_by([*_INPUT, *_LOGGED]).len())
    parts: dict[tuple[Any, ...], dict[Pose | None, list[Tally]]] = {}
    inputs: dict[tuple[Any, ...], LoggedInput] = {}
    for g in groups.iter_rows(named=True):
        inp = logged_input({**g, "start_yaw": None})
        if inp.digest in absent:
            continue
        key = (inp.digest, inp.instruction, inp.objects)
        inputs.setdefault(key, inp)
        fast = (g["resolution_method"] or "") in FAST_PATH_METHODS
        tally = Tally(
            g["len"], g["len"] * g["in_subset"], g["len"] * fast, {g["node_id"]: g["len"]}
        )
        parts.setdefault(key, {}).setdefault(inp.pose, []).append(tally)
    cases = []
    for key in sorted(parts, key=_case_order):
        at = tuple(
            sorted(((pose, Tally.of(ts)) for pose, ts in parts[key].items()), key=_pose_order)
        )
        inp = inputs[key]
        cases.append(
            Case(inp.instruction, inp.digest, inp.objects, Tally.of([t for _, t in at]), at)
        )
    return cases, skipped, absent


def _case_order(key: tuple[Any, ...]) -> tuple[str, str, tuple[str, ...]]:
    digest, instruction, objects = key
    return (digest or "", instruction, tuple(p.obj_id for p in objects))


def _pose_order(item: tuple[Pose | None, Tally]) -> tuple[float, float]:
    pose = item[0]
    return (-math.inf, -math.inf) if pose is None else (pose.x, pose.y)


def _coverage(n: int, skipped: int, absent: set[str], digest_dir: Path) -> str | None:
    """The stderr warning for skipped decisions; a UsageError when none can be re-resolved."""
    if not skipped:
        return None
    what = (
        f"{skipped} of {n + skipped} decisions cannot be re-resolved: their startups loaded "
        f"digest(s) {', '.join(sorted(absent))}, not found under {digest_dir}"
    )
    if n == 0:
        raise UsageError(
            f"sensitivity: {what}; point {opt('digest_dir')} at the directory holding them"
        )
    return f"sensitivity: {what}; the sweep covers only the other {n}"


def _tally(
    cases: Sequence[Case],
    resolver_for: dict[str | None, Resolver],
    threshold: float,
    frequency: int | None = None,
    consistency: float | None = None,
    promotions: int = 0,
) -> SweepRow:
    fast = subset_fast = different = esc = gained = 0
    for c in cases:
        resolver = resolver_for[c.digest].with_objects(c.objects)
        r = resolver.resolve(c.instruction, None)
        if r.wanted_pose or resolver.semantic_enabled:  # the answer may depend on the pose
            answers = [(resolver.resolve(c.instruction, pose), t) for pose, t in c.at]
        else:
            answers = [(r, c.total)]
        for r, t in answers:
            if r.method in FAST_PATH_METHODS:
                fast += t.n
                subset_fast += t.subset
                different += t.n - t.nodes.get(r.node_id, 0)
                gained += t.n - t.was_fast
            else:
                esc += t.was_fast
    return SweepRow(
        threshold,
        frequency,
        consistency,
        promotions,
        sum(c.total.n for c in cases),
        fast,
        sum(c.total.subset for c in cases),
        subset_fast,
        different,
        esc,
        gained,
    )


def _entries(m3: list[dict[str, Any]]) -> tuple[PromotionEntry, ...]:
    # Exactly the promotion list a digest compiled from this M3 would carry.
    return tuple(
        PromotionEntry(tuple(p["instruction_examples"]), p["node_id"], p["frequency"])
        for p in promotions(m3)
    )


def _threshold_sweep(
    a: Analysis, cases: Sequence[Case], loaded: dict[str, LoadedDigest], grid: Sequence[float]
) -> Iterator[SweepRow]:
    for t in track(grid, "threshold sweep", unit="thresholds"):
        resolvers: dict[str | None, Resolver] = {None: Resolver(a.env, (), t)}
        for md5, digest in loaded.items():
            resolvers[md5] = Resolver.from_digest(a.env, digest, t)
        yield _tally(cases, resolvers, t)


def sensitivity(
    a: Analysis,
    digest_dir: Path,
    thresholds: Sequence[float] = THRESHOLDS,
    frequencies: Sequence[int] = FREQUENCIES,
    consistencies: Sequence[float] = CONSISTENCIES,
) -> Sensitivity:
    """Run both sweeps over every decision of the analysis."""
    found = digests_by_md5(digest_dir)
    cases, skipped, absent = _cases(a, found)
    warning = _coverage(sum(c.total.n for c in cases), len(skipped), absent, digest_dir)
    needed = sorted({c.digest for c in cases if c.digest is not None})
    loaded = {md5: load_digest(found[md5]) for md5 in needed}
    policy = a.env.policy
    t0 = policy.m3_jaccard_threshold
    threshold_rows = tuple(_threshold_sweep(a, cases, loaded, thresholds))
    baseline = next(_threshold_sweep(a, cases, loaded, [t0]))
    frame = a.decisions  # extract_m3 reads its own columns (data.COLUMNS has them)
    at_policy = {(e.node_id, e.examples) for e in _entries(extract_m3(frame, policy.promotion))}
    missing = {
        (e.node_id, e.examples): e
        for d in loaded.values()
        for e in d.promotions
        if (e.node_id, e.examples) not in at_policy
    }
    # M3 is extracted once per consistency (at frequency 1); a larger min_frequency only
    # withdraws the records given fewer times, so the frequency axis needs no re-extraction.
    min_l3b = policy.promotion.min_l3b
    by_consistency = {
        c: extract_m3(frame, Promotion(min_frequency=1, min_consistency=c, min_l3b=min_l3b))
        for c in consistencies
    }
    promo_rows = []
    for f in track(frequencies, "promotion sweep", unit="frequencies"):
        often = Promotion(min_frequency=f, min_consistency=0.0, min_l3b=0)
        for c in consistencies:
            entries = _entries([r for r in by_consistency[c] if often.admits(r["frequency"], 1, 0)])
            resolver = Resolver(a.env, entries, t0)
            # Every case uses the re-extracted memory, whatever its start loaded.
            table = {c_.digest: resolver for c_ in cases}
            promo_rows.append(_tally(cases, table, t0, f, c, len(entries)))
    return Sensitivity(
        threshold_rows,
        tuple(promo_rows),
        baseline,
        t0,
        policy.promotion,
        {md5: str(found[md5]) for md5 in needed},
        tuple(skipped),
        tuple(missing[k] for k in sorted(missing)),
        warning,
    )
