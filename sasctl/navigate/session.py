"""`sasctl run`: wire environment, digest, resolver, robot, VLM seams and writer; run the loop."""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from sasctl.audit.writer import AuditWriter
from sasctl.digest.load import load_digest
from sasctl.env import load_env
from sasctl.errors import SasctlError, UsageError, check_seconds, opt
from sasctl.navigate.backends import BackendOptions, close_robot, open_robot
from sasctl.navigate.interrupts import Interrupts
from sasctl.navigate.l3b import vlm_seams
from sasctl.navigate.navigator import Navigator, Progress
from sasctl.navigate.provenance import provenance
from sasctl.navigate.records import RunInfo
from sasctl.resolve.types import Cascade
from sasctl.vlm.ollama import DEFAULT_TIMEOUT_S
from sasctl.vlm.settings import VlmSettings

# The schema's platform_id pattern (there `(?![\s\S])`, the end of the string: `$` would let a
# trailing newline through, and the id names the log file). At most 64 characters.
PLATFORM_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


@dataclass(frozen=True, slots=True)
class RunOptions:
    """Everything `sasctl run` was asked to do."""

    platform_id: str
    logs_dir: Path
    digest: Path | None = None
    env_dir: Path | None = None
    robot: BackendOptions = field(default_factory=BackendOptions)
    vlm: str = "none"
    vlm_timeout_s: float = DEFAULT_TIMEOUT_S
    vlm_concurrency: int = 1
    vlm_settings: VlmSettings = field(default_factory=VlmSettings)
    save_images: bool = True
    cascade: Cascade | None = None  # None: policy.yaml tunables.semantic.enabled decides


@dataclass(frozen=True, slots=True)
class RunSummary:
    """What a run did, for the closing summary."""

    log_path: Path
    session_id: str
    platform_id: str
    backend: str
    decisions: int
    outcomes: dict[str, int]
    methods: dict[str, int]
    stop_reason: str
    memory_status: str
    memory_warning: str | None

    def as_dict(self) -> dict[str, Any]:
        """JSON form (`--format json`)."""
        return {
            "log": str(self.log_path),
            "session_id": self.session_id,
            "platform_id": self.platform_id,
            "backend": self.backend,
            "decisions": self.decisions,
            "nav_outcomes": self.outcomes,
            "resolution_methods": self.methods,
            "stop_reason": self.stop_reason,
            "memory_status": self.memory_status,
            "memory_warning": self.memory_warning,
        }


def bridge_paths(items: list[str]) -> dict[str, str]:
    """`--bridge-path NAME=/path` items over the bridge's default endpoint paths."""
    from sasctl.navigate.backends.bridge import parse_paths

    return parse_paths(items) if items else {}


def check_platform_id(platform_id: str) -> str:
    """The id as given, or a usage error saying what an id may contain."""
    if not PLATFORM_ID.fullmatch(platform_id):
        raise UsageError(
            f"{opt('platform')} {platform_id!r}: use letters, digits, '.', '_' or '-', "
            "starting with a letter or digit (it names the log file)"
        )
    return platform_id


def run_session(
    opts: RunOptions,
    instructions: Iterable[str],
    *,
    progress: Progress | None = None,
    notify: Callable[[str], None] | None = None,
    interrupts: Interrupts | None = None,
    started: Callable[[Navigator], None] | None = None,
) -> RunSummary:
    """Load once, connect, log start-up, decide every instruction, log shutdown.

    `started` is called once the startup records are written, before the first instruction
    is taken (the mission endpoint starts serving then); `interrupts` lets the caller share
    the run's stop state.
    """
    from sasctl.resolve.resolver import Resolver, memory_warnings, wants_semantic

    check_platform_id(opts.platform_id)
    check_seconds(opt("robot_timeout"), opts.robot.timeout_s)
    check_seconds(opt("vlm_timeout"), opts.vlm_timeout_s)
    miss = opts.robot.miss_prob
    if miss is not None and not 0.0 <= miss <= 1.0:  # also false for NaN
        raise UsageError(f"{opt('miss_prob')} {miss!r}: must be a probability in [0, 1]")
    env = load_env(opts.env_dir)
    digest = load_digest(opts.digest)
    seams = vlm_seams(
        opts.vlm,
        env,
        digest,
        timeout_s=opts.vlm_timeout_s,
        concurrency=opts.vlm_concurrency,
        settings=opts.vlm_settings,
    )
    resolver = Resolver.from_digest(env, digest, semantic=wants_semantic(env, opts.cascade))
    warnings = memory_warnings(digest, resolver)
    # The startup record has one memory_warning field: it carries every memory warning.
    digest = replace(digest, warning="; ".join(warnings) or None)
    robot_opts = opts.robot
    if robot_opts.platform_id != opts.platform_id:
        robot_opts = replace(robot_opts, platform_id=opts.platform_id)
    # Connect before creating the log, so an unreachable robot leaves no empty log behind.
    bot = open_robot(robot_opts, env)
    if notify:  # said once the run is sure to start, not before an error
        for w in (*env.notes, *seams.warnings, *warnings):
            notify(w)
    try:
        writer = AuditWriter.create(opts.logs_dir, opts.platform_id, bot.clock.now())
        run = RunInfo(
            platform_id=opts.platform_id,
            backend=robot_opts.kind,
            provenance=provenance(),
            vlm_model=seams.model,
            vlm_provenance=seams.provenance,
            context_server=bot.context_server,
            platform_profile=bot.profile,
            settings=bot.settings,
            semantic=None if resolver.semantic is None else resolver.semantic.describe(),
        )
        interrupts = interrupts or Interrupts(notify)
        nav = Navigator(
            env, resolver, bot.robot, writer, run, digest, bot.clock,
            escalate=seams.escalate, confirm=seams.confirm, interrupts=interrupts,
            progress=progress, save_images=opts.save_images,
        )  # fmt: skip
        with interrupts.installed():
            nav.start()
            try:
                if started is not None:
                    started(nav)
                reason = nav.run_all(instructions)
            except SasctlError as err:
                nav.shutdown(f"error: {err}")
                raise
    finally:
        close_robot(bot.robot)
    return RunSummary(
        log_path=writer.path,
        session_id=writer.session_id,
        platform_id=opts.platform_id,
        backend=robot_opts.kind,
        decisions=len(nav.decisions),
        outcomes=dict(sorted(Counter(str(d.nav_outcome) for d in nav.decisions).items())),
        methods=dict(sorted(Counter(str(d.resolution_method) for d in nav.decisions).items())),
        stop_reason=reason,
        memory_status=digest.status,
        memory_warning=digest.warning,
    )
