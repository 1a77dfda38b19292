"""The navigator loop (Fig. 2): resolve → validate → navigate → confirm → append the record.

One `Navigator` drives one robot and writes one audit log. Per instruction:

1. L3a: `resolver.resolve(instruction, pose)` (the digest was loaded once, at start-up).
2. A negated instruction (`Resolution.reason == "negation"`) is never acted on: it is logged as
   `L3b_vlm_negation_blocked`, node -1, `clarification_requested`; the robot does not move.
3. An escalation goes to L3b through the `escalate` seam. An instruction that names a node id
   explicitly ("go to node 99") is not reinterpreted by a model: the id is proposed as is and the
   validator decides (it blocks a node the graph does not have).
4. [V] every proposed node is validated (allowlist, node exists, goal distance, no Spin); a
   blocked action is logged with the failed check and the robot does not move.
5. The robot navigates; after `mission_complete` at a node with POIs, arrival is confirmed.
6. [L] the decision record is appended and fsynced before the next instruction is taken.

Seams — issue 7 (L3b, branch `vlm`) plugs into exactly these two shapes:

``escalate: Callable[[str, Observation, Manifest], L3bDecision] | None``
    Called when L3a escalates (never for negations). Arguments: the instruction, an
    `Observation` whose `image_jpeg` holds the camera frame (fetched only on this path; None when
    the robot has no camera), and this cycle's `Manifest` (the only admissible targets).
    Return an `L3bDecision`: `node_id` set → the navigator validates it and, if allowed, drives
    there (`L3b_vlm` record); `node_id` None → an `escalated` record carrying `parse_status`,
    `raw_reply`, `reason` and `details` in `vlm_response`; the robot does not move. `vlm_ms`
    and `queue_ms` go to `timing.vlm_ms` / `timing.vlm_queue_ms`. `None` (`--vlm none`):
    every escalation is logged as `escalated` with its reason and the robot does not move.
``confirm: Callable[[int, Observation], Confirmation] | None``
    Called after `mission_complete` at a node that hosts POIs, with the node id and the
    `Observation` at arrival (`image_jpeg` set when a POI there has a visual signature and the
    robot has a camera). Return a `Confirmation` whose `record` is the logs' `confirmation`
    object; it never changes `nav_outcome`. `None`: `confirm.default_confirm` (pose-based for
    `none` signatures within `policy.pose_confirmation_radius_m`, a `skipped` record with the
    reason for visual ones). `confirm.pose_confirmation` is there to reuse for `none`.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from sasctl.audit.loggable import clip_text
from sasctl.audit.record import Decision, Method, Outcome, decision_record
from sasctl.audit.writer import AuditWriter
from sasctl.contract import Manifest, Observation, build_manifest, observe, validate_action
from sasctl.digest.load import LoadedDigest
from sasctl.env import Environment, Poi, Pose, euclidean
from sasctl.env.model import MAX_NODE_ID
from sasctl.fileio import inside, slug, write_atomic
from sasctl.navigate.backends.base import Cancellable, ObjectSource
from sasctl.navigate.clock import Clock
from sasctl.navigate.confirm import ConfirmFn, default_confirm, signature_at
from sasctl.navigate.interrupts import Abandon, Interrupts
from sasctl.navigate.records import (
    RunInfo,
    session_start_record,
    shutdown_record,
    startup_record,
)
from sasctl.navigate.types import NavResult, RobotBackend
from sasctl.perception import PerceptionFilter, settings
from sasctl.resolve.refs import is_node_id
from sasctl.resolve.types import Resolution
from sasctl.text import normalize
from sasctl.vlm.types import L3bDecision

EscalateFn = Callable[[str, Observation, Manifest], L3bDecision]
NO_VLM = "L3b unavailable: no VLM configured (--vlm none)"
STAGES = ("resolve", "escalate", "validate", "navigate", "confirm", "write")


class Resolves(Protocol):
    """L3a: the resolver of issue 3 (`Resolver.from_digest(env, digest)`)."""

    def resolve(self, instruction: str, pose: Pose) -> Resolution: ...

    def with_objects(self, objects: tuple[Poi, ...]) -> Resolves: ...


class Progress(Protocol):
    """Where the loop reports what it is doing (the live status line)."""

    def stage(self, instruction: str, stage: str) -> None: ...

    def decided(self, decision: Decision) -> None: ...


@dataclass
class StageTimes:
    """Cumulative wall time per stage (the benchmark reports the shares)."""

    seconds: dict[str, float] = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))

    def add(self, stage: str, since: float) -> float:
        """Add the time since `since` (perf_counter) to `stage`; returns now."""
        now = time.perf_counter()
        self.seconds[stage] += now - since
        return now


@dataclass(frozen=True, slots=True)
class _Proposal:
    node_id: int
    method: Method
    step: int | None
    resolution: Resolution
    l3b: L3bDecision | None = None
    image: bytes | None = None


class Navigator:
    """Drives one robot through instructions and writes its audit log."""

    def __init__(
        self,
        env: Environment,
        resolver: Resolves,
        robot: RobotBackend,
        writer: AuditWriter,
        run: RunInfo,
        digest: LoadedDigest,
        clock: Clock,
        *,
        escalate: EscalateFn | None = None,
        confirm: ConfirmFn | None = None,
        interrupts: Interrupts | None = None,
        progress: Progress | None = None,
        save_images: bool = True,
    ) -> None:
        self.env = env
        self.resolver = resolver
        self.robot = robot
        self.writer = writer
        self.run = run
        self.digest = digest
        self.clock = clock
        self.escalate = escalate
        self.manifest = build_manifest(env)
        self.confirm = confirm or default_confirm(
            self.manifest, env.policy.pose_confirmation_radius_m
        )
        self.interrupts = interrupts or Interrupts()
        self.progress = progress
        self.save_images = save_images
        self.times = StageTimes()
        # Protocol isinstance checks cost microseconds: decide them once, not per decision.
        self._live_objects = robot if isinstance(robot, ObjectSource) else None
        # Live detections reach the manifest and the resolver only through the v4.8 filter.
        self._perception = (
            None if self._live_objects is None else PerceptionFilter(env, env.policy.perception)
        )
        self.decisions: list[Decision] = []
        self._seq = 0
        self._last_key: str | None = None
        self._cycle = 0
        self._started = 0.0

    # -- records -------------------------------------------------------------------------

    def _append(self, record: dict[str, Any]) -> None:
        with self.interrupts.critical():
            self.writer.append(record)

    def start(self) -> None:
        """Write `session_start` and `navigator_startup`."""
        self._started = self.clock.now()
        w = self.writer
        self._append(
            session_start_record(
                w.session_id,
                self.run.platform_id,
                self._started,
                str(w.path),
                str(w.path.parent / w.session_id),
            )
        )
        startup = startup_record(self.run, self.env, self.digest, self.clock.now())
        if self._perception is not None:
            startup["perception_filter"] = settings(self._perception.tunables)
        self._append(startup)

    def shutdown(self, reason: str) -> None:
        """Write the `shutdown` record and close the log."""
        self._seq += 1
        now = self.clock.now()
        rec = shutdown_record(
            self.run.platform_id,
            self.writer.session_id,
            now,
            self._seq,
            reason,
            len(self.decisions),
            now - self._started,
        )
        # A third Ctrl-C during the last write: the line is complete anyway.
        with contextlib.suppress(Abandon):
            self._append(rec)
        self.writer.close()

    # -- the loop ------------------------------------------------------------------------

    def run_all(self, instructions: Iterable[str]) -> str:
        """Decide every instruction until input ends or a stop is requested; returns why."""
        reason = "end_of_input"
        source = iter(instructions)
        try:
            while not self.interrupts.stop_requested:
                with self.interrupts.idle():
                    instruction = next(source, None)
                if instruction is None or self.interrupts.stop_requested:
                    break
                self.decide(instruction)
        except Abandon:
            pass
        except (KeyboardInterrupt, EOFError):
            reason = "interrupted"
        if self.interrupts.stop_reason:
            reason = self.interrupts.stop_reason
        self.shutdown(reason)
        return reason

    def decide(self, instruction: str) -> Decision:
        """One decision cycle, logged before it returns."""
        self._seq += 1
        t = time.perf_counter()
        self._stage(instruction, "resolve")
        resolver, perception = self.resolver, None
        if self._live_objects is not None and self._perception is not None:
            # [A] is rebuilt per cycle when the robot reports live detections (§4.5), from
            # what the filter admits; the resolver sees the same objects (Steps 3-6).
            seen = self._perception.observe(self._live_objects.detections())
            self.manifest = build_manifest(self.env, seen.admitted)
            resolver = resolver.with_objects(seen.admitted)
            perception = seen.record()
        pose = self.robot.pose()
        res = resolver.resolve(instruction, pose)
        t = self.times.add("resolve", t)
        key = normalize(instruction)
        self._cycle = self._cycle + 1 if key == self._last_key else 1
        self._last_key = key
        # One typed draft per cycle, filled stage by stage and logged once.
        draft = Decision(
            seq=self._seq,
            platform_id=self.run.platform_id,
            instruction=instruction,
            cycle_number=self._cycle,
            start_pose=pose,
            end_pose=pose,
            timing={"resolve_ms": res.resolve_ms, "vlm_ms": 0.0, "nav_total_s": 0.0},
            resolution_step=res.step,
            escalation_reason=res.reason if res.escalated else None,
            m3_match_info=res.match,
            semantic_match=res.semantic,
            semantic_rewrite=res.rewrite,
            negation_markers=res.negation_markers,
            negation_forbidden_nodes=res.forbidden_nodes,
            perception=perception,
        )
        self._decide(instruction, res, draft, pose, t)
        # Like the v4.8 logs, a decision is stamped when it is logged, after confirmation.
        decision = draft
        decision.timestamp = self.clock.now()
        t = time.perf_counter()
        self._append(decision_record(decision))
        self.times.add("write", t)
        self.decisions.append(decision)
        if self.progress:
            self.progress.decided(decision)
        return decision

    def _stage(self, instruction: str, stage: str) -> None:
        if self.progress:
            self.progress.stage(instruction, stage)

    def _decide(
        self, instruction: str, res: Resolution, draft: Decision, pose: Pose, t: float
    ) -> None:
        if res.escalated and res.reason == "negation":
            draft.resolution_method = Method.NEGATION_BLOCKED
            draft.node_id = -1
            draft.nav_outcome = Outcome.CLARIFICATION
            return
        if not res.escalated:
            assert res.node_id is not None  # an L3a answer always names a node
            self._execute(_Proposal(res.node_id, res.method, res.step, res), draft, pose, t)
            return
        explicit = res.explicit_node
        if explicit is not None and not is_node_id(explicit):
            # "node -5", "node 10^30": no graph has it and no record field can carry it as a
            # node id; refused like a missing node, and a model is not asked to guess.
            draft.nav_outcome = Outcome.BLOCKED
            draft.escalation_reason = f"{res.reason}; not a node id (0..{MAX_NODE_ID})"
            return
        if explicit is not None and explicit not in self.env.nodes:
            # Step 1 refused an id the graph lacks; a model must not guess what was meant.
            draft.escalation_reason = None
            self._execute(_Proposal(explicit, Method.DETERMINISTIC, 1, res), draft, pose, t)
            return
        if self.escalate is None:
            draft.escalation_reason = f"{res.reason}; {NO_VLM}"
            return
        self._stage(instruction, "escalate")
        image = self.robot.camera_jpeg()
        obs = observe(self.manifest, pose, image, self.clock.now())
        l3b = self.escalate(instruction, obs, self.manifest)
        t = self.times.add("escalate", t)
        draft.timing.update(vlm_ms=l3b.vlm_ms, vlm_queue_ms=l3b.queue_ms)
        draft.vlm_response = _vlm_response(l3b)
        if l3b.node_id is None:
            draft.nav_outcome = Outcome.VLM_FAILED
            return
        prop = _Proposal(l3b.node_id, Method.L3B_VLM, None, res, l3b, image)
        self._execute(prop, draft, pose, t)

    def _execute(self, prop: _Proposal, draft: Decision, pose: Pose, t: float) -> None:
        node = self.env.nodes.get(prop.node_id)
        self._stage(draft.instruction, "validate")
        verdict = validate_action(
            self.manifest.nodes,
            self.env.policy,
            prop.node_id,
            pose,
            spin_active=self.robot.spinning(),
        )
        now = self.times.add("validate", t)
        draft.timing["validate_ms"] = (now - t) * 1000.0
        t = now
        draft.resolution_method = prop.method
        draft.node_id = prop.node_id
        draft.node_name = node.name if node else None
        draft.validation = verdict
        draft.resolution_step = prop.step
        if node is not None:
            draft.xy_error_m = euclidean(pose.x, pose.y, node.x, node.y)
        if not verdict.allowed:
            attempt = {
                "node_id": prop.node_id,
                "action": "ComputeRoute",
                "reason": verdict.reason,
                "checks_failed": list(verdict.checks_failed),
            }
            draft.nav_outcome = Outcome.BLOCKED
            draft.blocked_attempts = (attempt,)
            return
        assert node is not None  # the validator allows existing nodes only
        self._stage(draft.instruction, "navigate")
        images: dict[str, str | None] = {}
        draft.images = images
        start_jpeg = prop.image if prop.image is not None else self._camera()
        self._save(images, "start", start_jpeg, draft)
        nav = self._navigate(prop.node_id, pose)
        t = self.times.add("navigate", t)
        draft.nav_outcome = nav.outcome
        draft.end_pose = nav.end_pose
        draft.xy_error_m = nav.xy_error_m
        draft.distance_traveled_m = nav.distance_traveled_m
        draft.reroute_count = nav.reroute_count
        draft.nav_extra = nav.extra
        draft.timing["nav_total_s"] = nav.nav_total_s
        if nav.outcome == Outcome.MISSION_COMPLETE:
            self._stage(draft.instruction, "confirm")
            self._confirm(draft, prop.node_id, images)
            self.times.add("confirm", t)

    def _navigate(self, node_id: int, start: Pose) -> NavResult:
        t0 = self.clock.now()
        try:
            return self.robot.navigate(node_id)
        except Abandon:
            if isinstance(self.robot, Cancellable):
                self.robot.cancel()
            self.interrupts.request_stop("interrupted")
            end = self.robot.pose()
            node = self.env.nodes[node_id]
            return NavResult(
                outcome=Outcome.ABORTED,
                nav_total_s=round(self.clock.now() - t0, 2),
                start_pose=start,
                end_pose=end,
                xy_error_m=euclidean(end.x, end.y, node.x, node.y),
                # No odometry for an abandoned goal: the straight line is a lower bound.
                distance_traveled_m=euclidean(start.x, start.y, end.x, end.y),
            )

    def _confirm(self, draft: Decision, node_id: int, images: dict[str, str | None]) -> None:
        sig = signature_at(self.manifest, node_id)
        if sig is None:
            return
        t = time.perf_counter()
        jpeg = self._camera()
        self._save(images, "finish", jpeg, draft)
        obs = observe(
            self.manifest, self.robot.pose(), jpeg if sig.visual else None, self.clock.now()
        )
        draft.confirmation = self.confirm(node_id, obs).record
        draft.timing["confirm_ms"] = (time.perf_counter() - t) * 1000.0

    # -- images --------------------------------------------------------------------------

    def _camera(self) -> bytes | None:
        return self.robot.camera_jpeg() if self.save_images else None

    def _save(
        self, images: dict[str, str | None], which: str, jpeg: bytes | None, draft: Decision
    ) -> None:
        if jpeg is None or not self.save_images:
            return
        # Node names come from the map file: only a slug of one may name a folder.
        mission = slug(f"mission_{draft.seq}_{draft.node_name}")
        rel = Path(slug(self.writer.session_id)) / mission / f"{which}.jpg"
        write_atomic(inside(self.writer.path.parent, *rel.parts), jpeg)
        images[which] = rel.as_posix()


def _vlm_response(l3b: L3bDecision) -> dict[str, Any]:
    """The logs' `vlm_response` object from an L3b decision."""
    return {
        "node_id": l3b.node_id,
        "parse_status": l3b.parse_status,
        **clip_text("raw_reason", l3b.reason),
        **clip_text("raw_reply", l3b.raw_reply),
        "model": l3b.model,
        "vlm_ms": l3b.vlm_ms,
        **l3b.details,
    }
