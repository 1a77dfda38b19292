"""Replay: re-resolve every logged decision and compare with what the robot did (issue 3, item 6).

Each decision is re-resolved with the digest its startup record names (found by MD5 among the
files of the digest directory; a startup that loaded 0 associations replays with no memory), the
logged start pose, the startup's Jaccard threshold and the given environment. A logged L3a
decision must come back with the same method and node; a logged L3b decision must escalate.

A disagreement is *not reproducible from the log* when the live resolver used an input the log
does not carry: a digest that is not among the files, a start pose that was not logged, or, for
navigators before v4.8, the live YOLO detections that Steps 5 and 6 merged with the static POIs
(§4.2, Step 5: v4.8 is the version that prefers static objects). Such a record is reported with
the evidence, never made to agree. A decision that logged the v4.8 filter's admitted live
objects (`perception.admitted`) is re-resolved over the static POIs plus exactly those.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sasctl.audit.record import ESCALATED_METHODS, L3A_METHODS, Method
from sasctl.digest.load import LoadedDigest, load_digest
from sasctl.env import Environment, Pose, euclidean
from sasctl.errors import UsageError
from sasctl.progress import track
from sasctl.replay.evidence import nearest_detections
from sasctl.replay.inputs import LoggedInput, digests_by_md5, logged_input
from sasctl.replay.report import Answer, ReplayEntry, ReplayReport
from sasctl.resolve.resolver import Resolver
from sasctl.resolve.types import Cascade, Resolution

# Replay re-resolves with Algorithm 1 (the paper cascade) unless asked for the semantic cascade;
# with Algorithm 1 an answer of the semantic step (schema 2.2) depended on a model and an
# affordance file that Algorithm 1 does not have.
SEMANTIC = Method.SEMANTIC
# Steps 5 and 6 of navigators before this version used static POIs merged with YOLO detections.
STATIC_ONLY_SINCE = (4, 8)
CLASS_STEPS = frozenset({5, 6})
_VERSION = re.compile(r"v?(\d+)\.(\d+)(?:\.(\d+))?")


def version_tuple(version: str | None) -> tuple[int, ...] | None:
    """'v4.7.4' -> (4, 7, 4); None when absent or unparseable."""
    m = _VERSION.match(version or "")
    if m is None:
        return None
    return tuple(int(g) for g in m.groups() if g is not None)


def _rel(path: str, root: Path) -> str:
    p = Path(path)
    try:
        return p.relative_to(root).as_posix()
    except ValueError:
        return p.as_posix()


class _Resolvers:
    """One compiled resolver per (digest, threshold), built on first use."""

    def __init__(
        self, env: Environment, digests: dict[str, Path], root: Path, semantic: bool = False
    ) -> None:
        self.env = env
        self.semantic = semantic
        self.digests = digests
        self.root = root
        self.used: dict[str, str] = {}
        self._cache: dict[tuple[str | None, float | None], Resolver] = {}
        self._loaded: dict[str, LoadedDigest] = {}

    def get(
        self, row: dict[str, Any], inp: LoggedInput, threshold: float | None
    ) -> tuple[Resolver | None, str]:
        """The resolver for a startup's digest, or None and why it cannot be had."""
        md5, count = row["memory_digest_hash"], row["m3_preferences_count"]
        if inp.digest is None:
            key: str | None = None
            if md5 is not None:
                status = row["memory_status"]
                self.used[md5] = f"empty (startup: {count or 0} associations, status {status})"
        else:
            md5 = inp.digest
            path = self.digests.get(md5)
            if path is None:
                return None, f"digest {md5} ({count} associations) is not among the files"
            if md5 not in self._loaded:
                self._loaded[md5] = load_digest(path)
            self.used[md5] = _rel(str(path), self.root)
            key = md5
        ck = (key, threshold)
        if ck not in self._cache:
            if key is None:
                self._cache[ck] = Resolver(self.env, (), threshold, self.semantic)
            else:
                self._cache[ck] = Resolver.from_digest(
                    self.env, self._loaded[key], threshold, self.semantic
                )
        return self._cache[ck], ""


def _thresholds(startups: list[dict[str, Any]]) -> dict[str, list[tuple[int, float | None]]]:
    out: dict[str, list[tuple[int, float | None]]] = {}
    for s in startups:
        out.setdefault(s["file"], []).append((s["line"], s["m3_jaccard_threshold"]))
    return {k: sorted(v) for k, v in out.items()}


def _governing(lines: list[tuple[int, float | None]], line: int) -> float | None:
    value: float | None = None
    for at, v in lines:
        if at < line:
            value = v
    return value


def replay(
    logs: Path, digest_dir: Path, env: Environment, cascade: Cascade = "paper"
) -> ReplayReport:
    """Re-resolve every decision under `logs` and compare with the logged answer.

    With `cascade="semantic"` the decisions are re-resolved as the semantic cascade would have
    answered them: a logged escalation the step answers agrees when it names the node L3b chose
    (a note says so either way), and a logged semantic answer is re-resolved, not skipped."""
    from sasctl.audit import read_logs  # polars: only on this path, never on `sasctl resolve`

    if not logs.exists():
        raise UsageError(f"{logs}: no such file or directory")
    root = logs if logs.is_dir() else logs.parent
    log = read_logs([logs])
    resolvers = _Resolvers(env, digests_by_md5(digest_dir), digest_dir, cascade == "semantic")
    thresholds = _thresholds(log.startups.to_dicts())
    rows = sorted(log.decisions.to_dicts(), key=lambda r: (r["file"], r["line"]))
    entries = tuple(
        _replay_one(r, root, env, resolvers, thresholds)
        for r in track(rows, "replaying decisions", unit="decisions")
    )
    return ReplayReport(entries, resolvers.used, tuple(str(i) for i in log.issues))


def _replay_one(
    row: dict[str, Any],
    root: Path,
    env: Environment,
    resolvers: _Resolvers,
    thresholds: dict[str, list[tuple[int, float | None]]],
) -> ReplayEntry:
    file, line = _rel(row["file"], root), int(row["line"])
    inp = logged_input(row)
    instruction = inp.instruction
    logged = Answer(row["resolution_method"] or "", row["node_id"], row["node_name"])
    threshold = _governing(thresholds.get(row["file"], []), line)
    resolver, missing = resolvers.get(row, inp, threshold)
    session = row["session_group"] or ""
    if logged.method == SEMANTIC and not resolvers.semantic:
        missing = (
            f"answered by the L3a semantic step ({row['semantic_model_id']}, affordances md5"
            f" {row['affordances_md5']}); replay re-resolves with Algorithm 1 only"
        )
        resolver = None
    elif row.get("semantic_rewrite_rules") and not resolvers.semantic:
        rules = ", ".join(row["semantic_rewrite_rules"])
        missing = (
            f"answered after the semantic cascade rewrote it ({rules}) to"
            f" {row['semantic_rewrite_text']!r}; replay re-resolves with Algorithm 1 only"
        )
        resolver = None
    if resolver is None:
        return ReplayEntry(
            file,
            line,
            session,
            instruction=instruction,
            logged=logged,
            replayed=Answer("not_replayed", None),
            verdict="not_reproducible",
            evidence={"missing_input": missing},
        )
    pose = inp.pose
    # A v4.8 log names the live objects the filter admitted; the resolver had exactly those.
    live = resolver.with_objects(inp.objects)
    r = live.resolve(instruction, pose, explain=True)  # _unreproducible reads step5
    replayed = Answer(r.method, r.node_id, r.node_name, r.step, r.reason)
    if r.method == SEMANTIC and logged.method in ESCALATED_METHODS:
        return _semantic_instead(file, line, session, instruction, logged, replayed)
    agree = _agrees(logged, r) or _blocked_unknown_node(row, r)
    notes = tuple(_notes(row, r, agree))
    if agree:
        return ReplayEntry(file, line, session, instruction, logged, replayed, "agree", notes=notes)
    evidence = _unreproducible(row, r, pose, env)
    verdict = "not_reproducible" if evidence else "disagree"
    return ReplayEntry(file, line, session, instruction, logged, replayed, verdict, evidence, notes)


def _semantic_instead(
    file: str, line: int, session: str, instruction: str, logged: Answer, replayed: Answer
) -> ReplayEntry:
    """A logged escalation the semantic cascade answers: the same node L3b chose, or not."""
    if logged.node_id is None:
        evidence = {"no_logged_node": f"{logged.method} gave no node to compare node"
                    f" {replayed.node_id} of the semantic step with"}  # fmt: skip
        return ReplayEntry(file, line, session, instruction, logged, replayed,
                           "not_reproducible", evidence)  # fmt: skip
    same = replayed.node_id == logged.node_id
    note = (
        f"the semantic step answers node {replayed.node_id} without L3b"
        f" ({'the node' if same else 'not the node'} {logged.method} chose, {logged.node_id})"
    )
    verdict = "agree" if same else "disagree"
    return ReplayEntry(file, line, session, instruction, logged, replayed, verdict,
                       notes=(note,))  # fmt: skip


def _agrees(logged: Answer, r: Resolution) -> bool:
    if logged.method in L3A_METHODS | {SEMANTIC}:
        return r.method == logged.method and r.node_id == logged.node_id
    if logged.method in ESCALATED_METHODS:
        return r.escalated
    return False


def _blocked_unknown_node(row: dict[str, Any], r: Resolution) -> bool:
    """A logged L3a "node N" that the validator blocked on node_exists, which Step 1 refuses.

    `sasctl run` logs an explicit reference to a missing node as L3a_deterministic, step 1, node
    N, blocked, so that no model guesses what was meant; the resolver alone escalates it as
    `unknown_node: N`. Both say the same thing: N is not in the graph and the robot stays.
    """
    failed = row["checks_failed"] or []
    if row["resolution_method"] not in L3A_METHODS or row["allowed"] is not False:
        return False
    if not any(c.startswith("node_exists") for c in failed):
        return False
    head, _, ids = r.reason.partition(": ")
    return r.escalated and head == "unknown_node" and ids.split(", ") == [str(row["node_id"])]


def _notes(row: dict[str, Any], r: Resolution, agree: bool) -> Iterator[str]:
    if agree and _blocked_unknown_node(row, r):
        yield (
            f"logged {row['resolution_method']} to node {row['node_id']}, blocked on node_exists;"
            f" the resolver escalates it ({r.reason}): the same refusal"
        )
    if r.match is not None and row["m3_preference_idx"] is not None:
        if r.match["preference_idx"] != row["m3_preference_idx"]:
            yield (
                f"preference_idx: logged {row['m3_preference_idx']},"
                f" replayed {r.match['preference_idx']}"
            )
        logged_j = row["m3_jaccard"]
        if logged_j is not None and abs(r.match["jaccard_score"] - logged_j) > 5e-4:
            yield (
                f"jaccard_score: logged {logged_j}, replayed {r.match['jaccard_score']}"
                " (the live tokeniser differed from the published M3 keys on this text)"
            )
    if agree and r.step in CLASS_STEPS and _pre_static(row["navigator_version"]):
        yield (
            f"{row['navigator_version']} Step {r.step}: the live object set may have included"
            " YOLO detections; the static-POI answer coincides with the logged one"
        )
    if row["resolution_method"] == Method.NEGATION_BLOCKED and r.reason != "negation":
        yield f"logged as negation-blocked; replay escalated for {r.reason!r}"
    if row["resolution_method"] not in L3A_METHODS | ESCALATED_METHODS:
        yield f"unknown logged resolution_method {row['resolution_method']!r}"


def _pre_static(version: str | None) -> bool:
    v = version_tuple(version)
    return v is not None and v < STATIC_ONLY_SINCE


def _unreproducible(
    row: dict[str, Any], r: Resolution, pose: Pose | None, env: Environment
) -> dict[str, Any]:
    """Why the log cannot reproduce this decision, or {} when it should have."""
    classes = r.candidates.get("step5")
    needs_pose = r.step == 6 or r.wanted_pose
    if needs_pose and pose is None:
        return {"missing_input": "no start pose in the log; Step 6 needs one"}
    version = row["navigator_version"]
    class_step = r.step in CLASS_STEPS or (classes is not None and len(classes) == 1)
    if not (class_step and _pre_static(version) and row["resolution_method"] in L3A_METHODS):
        return {}
    (cls,) = classes or [None]
    inst = [p for p in env.pois if p.class_name == cls]
    logged_node = row["node_id"]
    evidence: dict[str, Any] = {
        "missing_input": "live YOLO detections (not logged)",
        "navigator_version": version,
        "rule": (
            f"navigators before v{'.'.join(map(str, STATIC_ONLY_SINCE))} merged YOLO detections"
            " into Steps 5-6; the log carries only the static POIs"
        ),
        "class": cls,
        "logged_node_hosts_static_instance": any(p.nearest_node_id == logged_node for p in inst),
    }
    if pose is not None:
        evidence["start_pose"] = [pose.x, pose.y, pose.yaw]
        evidence["static_instances"] = [
            {
                "obj_id": p.obj_id,
                "node_id": p.nearest_node_id,
                "distance_m": round(euclidean(pose.x, pose.y, p.x, p.y), 3),
            }
            for p in sorted(inst, key=lambda p: (euclidean(pose.x, pose.y, p.x, p.y), p.obj_id))
        ]
        if logged_node in env.nodes:
            evidence["logged_node_distance_m"] = round(env.distance(pose.x, pose.y, logged_node), 3)
    if cls is not None:
        prompts = nearest_detections(Path(row["file"]), row["session_id"] or "", cls)
        if prompts:
            evidence["session_prompts"] = prompts
    return evidence
