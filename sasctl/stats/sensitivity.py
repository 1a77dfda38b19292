"""Sensitivity (beyond the paper): how the fast path moves with the Step-0 threshold and the
promotion criteria, using the real resolver and the real extractor — neither is reimplemented.

Threshold sweep: every logged decision is re-resolved (`sasctl.resolve.resolver.Resolver`) with
the digest its startup loaded (found by MD5 in `--digests`; a start that loaded 0 associations
re-resolves with no memory), its logged start pose and the swept Jaccard threshold.

Promotion sweep: M3 is re-extracted from the same logs (`sasctl.extract.m3.extract_m3`) under each
(min_frequency, min_consistency) pair; its promoted records become the only Step-0 preferences and
every decision is re-resolved at the policy threshold. The public logs do not contain the seed
sessions that promoted S1, S2 and S3old, so this sweep asks what these logs alone would teach.

Per setting: the fast-path rate (all records and the scenario subset) and the decisions that would
resolve to a different node than the logged one, with the escalation flips in both directions.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sasctl.digest.compile import promotions
from sasctl.digest.load import LoadedDigest, PromotionEntry, load_digest
from sasctl.env import Pose, Promotion
from sasctl.errors import UsageError
from sasctl.extract.frame import prepare
from sasctl.extract.m3 import extract_m3
from sasctl.replay.inputs import digests_by_md5, logged_input
from sasctl.resolve.resolver import Resolver
from sasctl.stats.data import Analysis
from sasctl.stats.scenarios import FAST_PATH_METHODS

THRESHOLDS = tuple(round(0.3 + 0.05 * i, 2) for i in range(13))  # 0.30 … 0.90
FREQUENCIES = tuple(range(1, 11))  # 1 … 10
CONSISTENCIES = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


@dataclass(frozen=True, slots=True)
class Case:
    """One logged decision as the sweep needs it."""

    instruction: str
    pose: Pose | None
    method: str
    node_id: int | None
    in_subset: bool
    digest: str | None  # md5 of the digest to use; None = no memory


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


def _cases(a: Analysis, found: dict[str, Path]) -> tuple[list[Case], list[str], set[str]]:
    cases, skipped, absent = [], [], set()
    for r in a.decisions.sort(["file", "line"]).iter_rows(named=True):
        inp = logged_input(r)
        if inp.digest is not None and inp.digest not in found:
            skipped.append(
                f"{r['file']}:{r['line']}: digest {inp.digest} is not among the --digests files"
            )
            absent.add(inp.digest)
            continue
        cases.append(
            Case(
                inp.instruction,
                inp.pose,
                r["resolution_method"] or "",
                r["node_id"],
                r["scenario"] is not None,
                inp.digest,
            )
        )
    return cases, skipped, absent


def _coverage(n: int, skipped: int, absent: set[str], digest_dir: Path) -> str | None:
    """The stderr warning for skipped decisions; a UsageError when none can be re-resolved."""
    if not skipped:
        return None
    what = (
        f"{skipped} of {n + skipped} decisions cannot be re-resolved: their startups loaded "
        f"digest(s) {', '.join(sorted(absent))}, not found under --digests {digest_dir}"
    )
    if n == 0:
        raise UsageError(f"sensitivity: {what}; point --digests at the directory holding them")
    return f"sensitivity: {what}; the sweep covers only the other {n}"


def _tally(
    cases: Sequence[Case],
    resolver_for: dict[str | None, Resolver],
    threshold: float,
    frequency: int | None = None,
    consistency: float | None = None,
    promotions: int = 0,
) -> SweepRow:
    fast = subset_n = subset_fast = different = esc = gained = 0
    # A fleet's logs repeat the same few instructions: each distinct (digest, instruction,
    # pose) is resolved once for this setting.
    answers: dict[tuple[str | None, str, Pose | None], tuple[str, int | None]] = {}
    for c in cases:
        key = (c.digest, c.instruction, c.pose)
        answer = answers.get(key)
        if answer is None:
            r = resolver_for[c.digest].resolve(c.instruction, c.pose)
            answer = answers[key] = (r.method, r.node_id)
        method, node_id = answer
        is_fast = method in FAST_PATH_METHODS
        was_fast = c.method in FAST_PATH_METHODS
        fast += is_fast
        subset_n += c.in_subset
        subset_fast += c.in_subset and is_fast
        different += is_fast and node_id != c.node_id
        esc += was_fast and not is_fast
        gained += is_fast and not was_fast
    return SweepRow(
        threshold,
        frequency,
        consistency,
        promotions,
        len(cases),
        fast,
        subset_n,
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
    for t in grid:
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
    warning = _coverage(len(cases), len(skipped), absent, digest_dir)
    needed = sorted({c.digest for c in cases if c.digest is not None})
    loaded = {md5: load_digest(found[md5]) for md5 in needed}
    policy = a.env.policy
    t0 = policy.m3_jaccard_threshold
    threshold_rows = tuple(_threshold_sweep(a, cases, loaded, thresholds))
    baseline = next(_threshold_sweep(a, cases, loaded, [t0]))
    frame = prepare(a.decisions)
    at_policy = {(e.node_id, e.examples) for e in _entries(extract_m3(frame, policy.promotion))}
    missing = {
        (e.node_id, e.examples): e
        for d in loaded.values()
        for e in d.promotions
        if (e.node_id, e.examples) not in at_policy
    }
    promo_rows = []
    for f in frequencies:
        for c in consistencies:
            crit = Promotion(min_frequency=f, min_consistency=c, min_l3b=policy.promotion.min_l3b)
            entries = _entries(extract_m3(frame, crit))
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
