"""The `sasctl` command line: parse options, call one function, render its result.

Heavy libraries (polars, scipy, matplotlib) are imported inside commands so that
`sasctl resolve` starts fast. Library errors name options by parameter (`errors.opt`); this
module alone spells them as flags (`spell`), maps errors to exit codes and reads the config
defaults (`sasctl.config`) into click's default map.
"""

from __future__ import annotations

import copy
import inspect
import sys
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption

from sasctl.config import KEYS as DEFAULTS
from sasctl.errors import (
    EXIT_INTERRUPTED,
    EXIT_RUNTIME,
    EXIT_USAGE,
    SasctlError,
    UsageError,
    default_spelling,
)
from sasctl.render import Format, visible

if TYPE_CHECKING:
    from sasctl.config import Config
    from sasctl.env import Pose
    from sasctl.stats import api
    from sasctl.vlm.settings import VlmSettings


class PlainArgument(TyperArgument):
    """An argument shown by its metavar (`LOGS...`), without `{name}` or a Python type."""

    def make_metavar(self, ctx: Any, *, usage: bool = False) -> str:
        name = self.metavar or (self.name or "").upper()
        return f"[{name}]" if usage and not self.required else name

    def get_usage_pieces(self, ctx: Any) -> list[str]:
        return [] if self.hidden else [self.make_metavar(ctx, usage=True)]  # old spellings


def _untyped(t: Any) -> Any:
    """A copy of a click type that names no type in the help (`<str>`), converting the same."""
    shown = type(f"Untyped{type(t).__name__}", (type(t),), {"get_metavar": lambda *_a, **_k: ""})
    plain = copy.copy(t)
    plain.__class__ = shown
    return plain


def _plain(params: list[Any]) -> list[Any]:
    """Help without Python-ish metavars: arguments by name, flags (--help too) bare."""
    for p in params:
        if isinstance(p, TyperArgument) and not isinstance(p, PlainArgument):
            p.__class__ = PlainArgument
            p.type = _untyped(p.type)
        elif isinstance(p, TyperOption) and p.is_flag and p.metavar is None:
            p.metavar = ""
    return params


class PlainCommand(TyperCommand):
    """A command whose help reads like git's and ruff's (see `_plain`)."""

    def get_params(self, ctx: Any) -> list[Any]:
        return _plain(super().get_params(ctx))


class PlainGroup(TyperGroup):
    """A group whose own options (--version, completion) are shown the same way."""

    def get_params(self, ctx: Any) -> list[Any]:
        return _plain(super().get_params(ctx))


app = typer.Typer(
    cls=PlainGroup,
    name="sasctl",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)
env_app = typer.Typer(
    cls=PlainGroup,
    help="The robot's world: route graph, POIs, safety policy.",
    no_args_is_help=True,
)
app.add_typer(env_app, name="env")

# Options whose flag is not the parameter name with dashes (see errors.opt).
FLAGS: dict[str, str] = {"fmt": "--format", "csv_file": "--csv", "vlm_options": "--vlm-option"}


def spell(name: str) -> str:
    """The flag of the option a library error names by its parameter name."""
    return FLAGS.get(name, default_spelling(name))


def _opt(*names: str, help: str, metavar: str | None = None, **kw: Any) -> Any:
    """typer.Option with a plain metavar (`FILE`, `X,Y[,YAW]`) instead of a Python type."""
    return typer.Option(*names, help=help, metavar=metavar, **kw)


def _flag(*names: str, help: str, **kw: Any) -> Any:
    """A boolean flag: no metavar at all."""
    return typer.Option(*names, help=help, metavar="", **kw)


def _hidden(name: str) -> Any:
    """A deprecated spelling kept working (hidden from --help; a warning names the new one)."""
    return typer.Option(name, hidden=True)


def _deprecated(new: Any, old: Any, old_flag: str, new_flag: str) -> Any:
    """The value of an option given under either name; the old name warns."""
    if old is None:
        return new
    from sasctl.render import warn

    warn(f"{old_flag} is deprecated: use {new_flag}")
    if new is not None:
        raise UsageError(f"give {new_flag} only once (not also {old_flag})")
    return old


FormatOpt = Annotated[
    Format, _opt("--format", "-f", help="Output format.", metavar="table|json|csv|md")
]
EnvOpt = Annotated[
    Path | None,
    _opt("--env", help="Map directory (default: the bundled FIIR corridor).", metavar="DIR"),
]
DigestOpt = Annotated[
    Path | None, _opt("--digest", help="Compiled memory digest (a file).", metavar="FILE")
]
DigestDirOpt = Annotated[
    Path | None,
    _opt(
        "--digest-dir",
        help="Directory of the digests the logged startups loaded (found by MD5).",
        metavar="DIR",
    ),
]
OldDigestsOpt = Annotated[Path | None, _hidden("--digests")]
PoseOpt = Annotated[
    str | None,
    _opt(
        "--pose", help="Robot pose in the map frame (default: none; 0,0,0 in prompts).",
        metavar="X,Y[,YAW]",
    ),
]  # fmt: skip
VlmTimeoutOpt = Annotated[
    float, _opt("--vlm-timeout", help="Seconds to wait for one VLM reply.", metavar="SECONDS")
]
VlmOptionOpt = Annotated[
    list[str] | None,
    _opt(
        "--vlm-option",
        help="Repeatable: temperature, seed, num_ctx, num_predict, think, keep_alive (8h).",
        metavar="KEY=VALUE",
    ),
]
QuietOpt = Annotated[
    bool, _flag("--quiet", "-q", help="No progress or per-decision lines on stderr.")
]
JobsOpt = Annotated[
    int | None,
    _opt(
        "--jobs", "-j", help="Worker processes over the files (default: one per core; 1: none).",
        metavar="N",
    ),
]  # fmt: skip
LOGS_HELP = "Audit logs: files, directories, globs; - reads one log from stdin."
LogsArg = Annotated[list[str], typer.Argument(help=LOGS_HELP, metavar="LOGS...")]
LogArg = Annotated[Path, typer.Argument(help="Audit logs: a file or a directory.", metavar="LOGS")]
MemoryOpt = Annotated[
    Path | None,
    _opt("--memory", help="Memory directory (M1..M5 and the digest).", metavar="DIR"),
]


def _progress(quiet: bool, fmt: Format | None = None) -> None:
    """Progress bars on stderr: only on a terminal, never with --quiet or --format json."""
    from sasctl import progress

    progress.enable(sys.stderr.isatty() and not quiet and fmt is not Format.json)


class CascadeChoice(StrEnum):
    """`--cascade` values: Algorithm 1 alone, or Algorithm 1 then the semantic step."""

    paper = "paper"
    semantic = "semantic"


CascadeOpt = Annotated[
    CascadeChoice | None,
    _opt(
        "--cascade",
        help="paper: exactly Algorithm 1; semantic: Steps 0-6, then the semantic step. Default:"
        " paper, unless policy.yaml sets tunables.semantic.enabled.",
        metavar="paper|semantic",
    ),
]


# replay's own: Algorithm 1 unless asked (neither the config's `cascade` nor a policy applies),
# so the paper's reproduction is what `sasctl replay` checks.
ReplayCascadeOpt = Annotated[
    CascadeChoice,
    _opt(
        "--cascade",
        help="paper (default): re-resolve with Algorithm 1; semantic: show how the semantic"
        " cascade would have answered the logged instructions.",
        metavar="paper|semantic",
    ),
]


def pose_option(text: str | None, flag: str) -> Pose | None:
    """A pose option's value, or None when it was not given; errors name the flag."""
    from sasctl.env import BadPose, Pose

    if text is None:
        return None
    try:
        return Pose.parse(text)
    except BadPose as err:
        raise BadPose(f"{flag} {err}") from None


def _version(value: bool) -> None:
    if value:
        from sasctl import __version__

        sys.stdout.write(f"sasctl {__version__}\n")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool,
        _flag("--version", "-V", help="Print the version and exit.", callback=_version,
              is_eager=True),
    ] = False,
) -> None:  # fmt: skip
    """The Semantic Autonomy Stack toolkit: resolve, run, validate, extract, digest, stats.

    Defaults: ./sasctl.toml, ~/.config/sasctl/config.toml, SASCTL_* (`sasctl config show`).

    Exit: 0 ok, 1 invalid data/disagreement, 2 usage/config, 3 robot/VLM unavailable, 130 Ctrl-C.
    """


@app.command(cls=PlainCommand)
def validate(
    logs: LogsArg, jobs: JobsOpt = None, quiet: QuietOpt = False, fmt: FormatOpt = Format.table
) -> None:
    """Validate audit logs against schemas/audit_v2.json (exit 1 when any record is invalid)."""
    _progress(quiet, fmt)
    from sasctl.audit.validate import validate_paths
    from sasctl.fileio import stdin_as_file
    from sasctl.views.validate import show_validation

    with stdin_as_file(logs) as paths:
        report = validate_paths(paths, jobs=jobs)
        show_validation(report, fmt)
    raise typer.Exit(0 if report.valid else 1)


@env_app.command("show", cls=PlainCommand)
def env_show(env: EnvOpt = None, fmt: FormatOpt = Format.table) -> None:
    """Nodes, edges and POIs by class of an environment."""
    from sasctl.env import load_env
    from sasctl.render import warn
    from sasctl.views.env import show_env

    e = load_env(env)
    for note in e.notes:
        warn(note)
    show_env(e, fmt)


@env_app.command("check", cls=PlainCommand)
def env_check(
    env: EnvOpt = None,
    directory: Annotated[Path | None, typer.Argument(hidden=True)] = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Load a map directory (route_graph + POIs + policy.yaml + classes.yaml): the first defect,
    or a summary."""
    from sasctl.env import load_env
    from sasctl.render import warn
    from sasctl.resolve.semantic.affordances import check_vocabulary
    from sasctl.views.env import show_check

    where = _deprecated(env, directory, "env check DIR", "env check --env DIR")
    e = load_env(where)
    for note in (*e.notes, *check_vocabulary(e)):
        warn(note)
    show_check(where, e, fmt)


@env_app.command("init", cls=PlainCommand)
def env_init(
    graph: Annotated[
        Path, typer.Argument(help="A Nav2 Route Server graph (GeoJSON).", metavar="GRAPH")
    ],
    directory: Annotated[Path, typer.Argument(help="New map directory to create.", metavar="DIR")],
) -> None:
    """Scaffold a map directory: the graph, an empty POI file, policy.yaml and site.yaml."""
    from sasctl.env import load_env
    from sasctl.env.init import init_map
    from sasctl.render import out

    written = init_map(graph, directory)
    e = load_env(directory)
    out(
        f"{directory}: wrote {', '.join(p.name for p in written)}: {len(e.nodes)} nodes, "
        f"{len(e.edges)} edges, {len(e.pois)} POIs; add POIs to {written[1].name}"
    )


@env_app.command("embed", cls=PlainCommand)
def env_embed(env: EnvOpt = None) -> None:
    """Store the semantic step's phrase vectors beside the map's classes.yaml (.vectors.npz)."""
    from sasctl.env import load_env
    from sasctl.render import out
    from sasctl.resolve.semantic.step import write_vectors

    path, n = write_vectors(load_env(env))
    out(f"wrote {path}: {n} phrases")


# -- run: the navigator (issue 6) ----------------------------------------------------------


class Backend(StrEnum):
    """`--backend` values."""

    sim = "sim"
    bridge = "bridge"
    nav2 = "nav2"


@app.command(cls=PlainCommand)
def run(
    ctx: typer.Context,
    platform: Annotated[
        str, _opt("--platform", help="Platform id, e.g. xplorer-b.", metavar="ID")
    ],
    digest: DigestOpt = None,
    logs: Annotated[
        Path, _opt("--logs", help="Directory for the audit log.", metavar="DIR")
    ] = Path("logs"),
    file: Annotated[
        Path | None,
        _opt("--file", help="Instructions, one per line ('-' = stdin).", metavar="FILE"),
    ] = None,
    cascade: CascadeOpt = None,
    backend: Annotated[Backend, _opt("--backend", help="Robot.", metavar="sim|bridge|nav2")] = (
        Backend.sim
    ),
    bridge_url: Annotated[
        str | None,
        _opt("--bridge-url", help="Robot context server.", metavar="http://HOST:8080"),
    ] = None,
    bridge_path: Annotated[
        list[str] | None,
        _opt("--bridge-path", help="Endpoint path (pose, camera, ...).", metavar="NAME=/PATH"),
    ] = None,
    robot_timeout: Annotated[
        float,
        _opt("--robot-timeout", help="Seconds to wait for the robot per request.",
             metavar="SECONDS"),
    ] = DEFAULTS["robot_timeout"].default,
    old_timeout: Annotated[float | None, _hidden("--timeout")] = None,
    vlm: Annotated[
        str,
        _opt("--vlm", help="L3b model (openai:// for vLLM, llama.cpp, LM Studio).",
             metavar="none|ollama://HOST:PORT/MODEL|openai://HOST:PORT/MODEL|replay:FILE"),
    ] = DEFAULTS["vlm"].default,
    vlm_options: VlmOptionOpt = None,
    vlm_timeout: VlmTimeoutOpt = DEFAULTS["vlm_timeout"].default,
    vlm_concurrency: Annotated[
        int, _opt("--vlm-concurrency", help="VLM calls in flight in this process.", metavar="N")
    ] = 1,
    seed: Annotated[int, _opt("--seed", help="Sim: random seed.", metavar="N")] = 0,
    miss_prob: Annotated[
        float | None,
        _opt("--miss-prob", help="Sim: probability a run is missed (default: measured).",
             metavar="P"),
    ] = None,
    realtime: Annotated[bool, _flag("--realtime", help="Sim: pace navigation in real time.")] = (
        False
    ),
    start: Annotated[
        str | None,
        _opt("--start", help="Sim: start pose (default 0,0,0).", metavar="X,Y[,YAW]"),
    ] = None,
    images: Annotated[
        bool, _flag("--images/--no-images", help="Save start/finish camera frames.")
    ] = True,
    detections: Annotated[
        Path | None,
        _opt("--detections", help="Sim: scripted live detections, one JSONL line each.",
             metavar="FILE"),
    ] = None,
    quiet: QuietOpt = False,
    listen: Annotated[
        str | None,
        _opt("--listen", help="Take missions over HTTP (e.g. 127.0.0.1:8765).",
             metavar="HOST:PORT"),
    ] = None,
    token: Annotated[
        str | None,
        _opt("--token", envvar="SASCTL_TOKEN", help="--listen: bearer token clients must send.",
             metavar="TOKEN"),
    ] = None,
    queue_size: Annotated[
        int, _opt("--queue-size", help="--listen: missions that may wait in the queue.",
                  metavar="N")
    ] = 16,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:  # fmt: skip
    """Navigate: resolve, validate, drive, confirm and log each instruction (file, pipe, prompt).

    With --listen, instructions come from HTTP clients instead (POST /missions).
    """
    from sasctl.navigate.backends import BackendOptions
    from sasctl.navigate.instructions import instruction_source
    from sasctl.navigate.session import RunOptions, bridge_paths, run_session
    from sasctl.views.run import RunStatus, show_run_summary

    if old_timeout is not None:
        given = robot_timeout if _set_by_user(ctx, "robot_timeout") else None
        robot_timeout = _deprecated(given, old_timeout, "--timeout", "--robot-timeout")
    prof = _profile(ctx, platform)
    paths = list(bridge_path or [])
    if "camera" in prof and not any(p.startswith("camera=") for p in paths):
        paths.append(f"camera={prof['camera']}")
    status = RunStatus(quiet=quiet)
    opts = RunOptions(
        platform_id=platform,
        logs_dir=logs,
        digest=digest,
        env_dir=env,
        robot=BackendOptions(
            kind=str(prof.get("backend", backend.value)),
            platform_id=platform,
            seed=seed,
            miss_prob=miss_prob,
            realtime=realtime,
            start=pose_option(start, "--start"),
            bridge_url=prof.get("bridge_url", bridge_url),
            bridge_paths=bridge_paths(paths),
            timeout_s=float(prof.get("robot_timeout", robot_timeout)),
            speed_ms=prof.get("speed"),
            detections=detections,
        ),
        vlm=vlm,
        vlm_timeout_s=vlm_timeout,
        vlm_concurrency=vlm_concurrency,
        vlm_settings=_vlm_settings(ctx, vlm_options),
        save_images=images,
        cascade=None if cascade is None else cascade.value,
    )
    try:
        if listen is not None:
            from sasctl.errors import UsageError
            from sasctl.missions.listen import parse_listen, serve_missions

            if file is not None:
                raise UsageError("--listen takes missions over HTTP; it cannot be used with --file")
            where = parse_listen(listen, token, queue_size)
            summary = serve_missions(opts, where, progress=status, notify=status.note)
        else:
            source = instruction_source(file)
            summary = run_session(opts, source, progress=status, notify=status.note)
    finally:
        status.stop()
    show_run_summary(summary, fmt)


def _vlm_settings(ctx: typer.Context, pairs: list[str] | None) -> VlmSettings:
    """`--vlm-option` pairs, or the config's `vlm_options`, whose errors name file and key."""
    from sasctl.errors import ConfigError
    from sasctl.vlm.settings import parse_vlm_options

    source = ctx.get_parameter_source("vlm_options")
    if source is None or source.name != "DEFAULT_MAP":
        return parse_vlm_options(pairs or [])
    origin = _config().get("vlm_options").source  # "file PATH" or "env SASCTL_VLM_OPTIONS"
    kind, _, where = origin.partition(" ")
    prefix = f"{where}: vlm_options:" if kind == "file" else f"{where}:"
    try:
        return parse_vlm_options(pairs or [])
    except UsageError as err:
        raise ConfigError(err.render(lambda _: prefix)) from None


def _set_by_user(ctx: typer.Context, name: str) -> bool:
    """True when an option came from the command line or a SASCTL_* variable (not a file)."""
    source = ctx.get_parameter_source(name)
    if source is not None and source.name == "COMMANDLINE":
        return True
    value = _config().values.get(name)
    return value is not None and value.source.startswith("env ")


def _profile(ctx: typer.Context, platform: str) -> dict[str, Any]:
    """The platform profile's values for the options neither flags nor environment set."""
    return {
        key: v.value
        for key, v in _config().profile(platform).items()
        if key in ("camera", "speed") or not _set_by_user(ctx, key)
    }


# ---- vlm: L3b prompts and endpoints (issue 7) ------------------------------------------------
vlm_app = typer.Typer(
    cls=PlainGroup,
    help="L3b vision-language model: show prompts, check an endpoint, serve a fake Ollama.",
    no_args_is_help=True,
)
app.add_typer(vlm_app, name="vlm")


@vlm_app.command("prompt", cls=PlainCommand)
def vlm_prompt(
    instruction: Annotated[
        str | None, typer.Argument(help="The operator's instruction.", metavar="INSTRUCTION")
    ] = None,
    digest: DigestOpt = None,
    pose: PoseOpt = None,
    no_image: Annotated[
        bool, _flag("--no-image", help="Word the prompt as if no camera frame is attached.")
    ] = False,
    confirm: Annotated[
        int | None,
        _opt("--confirm", help="Show the confirmation prompt for this node.", metavar="NODE"),
    ] = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Print the exact L3b prompt (six sections of §4.3) the model would be sent."""
    from sasctl.navigate.inspect import show_prompt
    from sasctl.views.vlm import show_prompt as render

    render(
        show_prompt(
            instruction,
            env_dir=env,
            digest=digest,
            pose=pose_option(pose, "--pose"),
            image=not no_image,
            confirm_node=confirm,
        ),
        fmt,
    )


@vlm_app.command("check", cls=PlainCommand)
def vlm_check(
    spec: Annotated[
        str,
        typer.Argument(
            help="The endpoint.",
            metavar="ollama://HOST:PORT/MODEL|openai://HOST:PORT/MODEL|replay:FILE",
        ),
    ],
    vlm_timeout: VlmTimeoutOpt = DEFAULTS["vlm_timeout"].default,
    fmt: FormatOpt = Format.table,
) -> None:
    """Check that a VLM endpoint answers and has the model pulled (exit 3 when not)."""
    from sasctl.navigate.inspect import check_vlm
    from sasctl.views.vlm import show_check

    show_check(check_vlm(spec, vlm_timeout), fmt)


@vlm_app.command("fake-ollama", cls=PlainCommand)
def vlm_fake_ollama(
    script: Annotated[
        Path, typer.Argument(help="JSONL replies (the replay format).", metavar="SCRIPT")
    ],
    port: Annotated[
        int, _opt("--port", help="Port on 127.0.0.1 (0 picks a free one).", metavar="N")
    ] = 0,
    model: Annotated[
        list[str] | None, _opt("--model", help="Models it has.", metavar="NAME")
    ] = None,
    parallel: Annotated[int, _opt("--parallel", help="Inference slots.", metavar="N")] = 1,
    delay: Annotated[
        float,
        _opt("--delay", help="Seconds of 'inference' for entries without delay_s.",
             metavar="SECONDS"),
    ] = 0.0,
) -> None:  # fmt: skip
    """Serve a scripted Ollama on 127.0.0.1 until Ctrl-C (prints the --vlm value to use)."""
    from sasctl.vlm.fake_ollama import serve

    serve(
        script, port=port, models=tuple(model or ["qwen3.5:4b"]), parallel=parallel, delay_s=delay
    )


# ---------------------------------------------------------------- sasctl stats (issue 5)
stats_app = typer.Typer(
    cls=PlainGroup,
    help="The paper's tables, statistical tests, figures and report, from the audit logs.",
    no_args_is_help=True,
)
app.add_typer(stats_app, name="stats")
OutOpt = Annotated[Path, _opt("--out", help="Output directory.", metavar="DIR")]


def _sel(name: str, help: str) -> Any:
    return Annotated[str | None, _opt(name, help=help + "; `all` drops the filter.", metavar="ID")]


# The selection options, defined once. `one`: the table's own selection (learning, transfer,
# concurrent); `sides`: the two selections the L3b-versus-L3a commands compare (latency, tests,
# discrepancies, figures, report), overriding the scenario file's `learning` (L3b) and
# `transfer` (L3a) entries, so logs written by `sasctl run` into any directory can be analysed.
SELECTION_OPTIONS: dict[str, dict[str, Any]] = {
    "session": {"session": _sel("--session", "Session group (e.g. session_b)")},
    "platform": {"platform": _sel("--platform", "platform_id (e.g. xplorer-b)")},
    "sides": {
        "l3b_session": _sel("--l3b-session", "L3b side's session group (default session_a)"),
        "l3b_platform": _sel("--l3b-platform", "L3b side's platform_id (default xplorer-c)"),
        "l3a_session": _sel("--l3a-session", "L3a side's session group (default session_b)"),
        "l3a_platform": _sel("--l3a-platform", "L3a side's platform_id (default xplorer-b)"),
    },
}
COMMON_OPTIONS: dict[str, Any] = {
    "scenarios": Annotated[
        Path | None,
        _opt(
            "--scenarios", help="Scenario pattern file (default: the shipped one).", metavar="FILE"
        ),
    ],
    "env": EnvOpt,
    "quiet": QuietOpt,
}


@dataclass(frozen=True, slots=True)
class StatsArgs:
    """The logs and selection options of a stats command, gathered in one place."""

    logs: list[str]
    scenarios: Path | None = None
    env: Path | None = None
    session: str | None = None
    platform: str | None = None
    l3b_session: str | None = None
    l3b_platform: str | None = None
    l3a_session: str | None = None
    l3a_platform: str | None = None
    quiet: bool = False

    def inputs(self) -> api.Inputs:
        """`stats.api.Inputs` for these logs."""
        from sasctl.stats import api

        return api.Inputs(self.logs, self.scenarios, self.env)

    def sides(self) -> api.Sides:
        """`stats.api.Sides` from the --l3b-*/--l3a-* options."""
        from sasctl.stats import api

        return api.Sides(self.l3b_session, self.l3b_platform, self.l3a_session, self.l3a_platform)


def stats_command(name: str, *groups: str) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """Register `fn(args: StatsArgs, **own)` as `sasctl stats NAME` with the shared options.

    Every stats command gets LOGS..., --scenarios and --env; `groups` add the selection options
    above. The command's own options follow its LOGS; `-` among LOGS reads a log from stdin.
    """

    def register(fn: Callable[..., None]) -> Callable[..., None]:
        own = [p for p in inspect.signature(fn, eval_str=True).parameters.values()][1:]
        shared = {"logs": LogsArg, **COMMON_OPTIONS}
        for g in groups:
            shared.update(SELECTION_OPTIONS[g])
        kw = inspect.Parameter.KEYWORD_ONLY
        params = [inspect.Parameter("logs", inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                    annotation=LogsArg)]  # fmt: skip
        params += [p.replace(kind=kw) for p in own]
        params += [inspect.Parameter(k, kw, annotation=a, default=None)
                   for k, a in shared.items() if k != "logs"]  # fmt: skip
        taken = set(shared)

        def command(**kwargs: Any) -> None:
            from sasctl.fileio import stdin_as_file

            with stdin_as_file(kwargs.pop("logs")) as logs:
                args = StatsArgs(logs, **{k: kwargs.pop(k) for k in list(kwargs) if k in taken})
                _progress(args.quiet, kwargs.get("fmt"))
                fn(args, **kwargs)

        command.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
        command.__annotations__ = {p.name: p.annotation for p in params}
        command.__doc__ = fn.__doc__
        command.__name__ = fn.__name__
        stats_app.command(name, cls=PlainCommand)(command)
        return fn

    return register


@stats_command("funnel")
def stats_funnel(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Inclusion funnel: logged decisions, per-scenario and outside counts per session."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, funnel_view

    emit(funnel_view(api.funnel(a.inputs())), fmt)


@stats_command("learning", "session", "platform")
def stats_learning(
    a: StatsArgs,
    scenario: Annotated[str | None, _opt("--scenario", help="Scenario id.", metavar="ID")] = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Table 10: each decision of one instruction on one platform; mean ± SD, consistency."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, learning_view

    emit(learning_view(api.learning(a.inputs(), a.session, a.platform, scenario)), fmt)


@stats_command("transfer", "session", "platform")
def stats_transfer(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Table 11: per scenario N, method, target, accuracy, resolve ms, navigation success."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, transfer_view

    emit(transfer_view(api.transfer(a.inputs(), a.session, a.platform)), fmt)


@stats_command("concurrent", "session")
def stats_concurrent(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Table 12: concurrent pairs, one decision per robot, and the shared-digest check."""
    from sasctl.stats import api
    from sasctl.views.stats import concurrent_view, emit

    emit(concurrent_view(api.concurrent(a.inputs(), a.session)), fmt)


@stats_command("latency", "sides")
def stats_latency(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Fig. 10 table: L3b VLM time against L3a M3 resolve time, and the speedup."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, latency_view

    emit(latency_view(api.latency(a.inputs(), a.sides())), fmt)


@stats_command("fastpath")
def stats_fastpath(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Fast-path (L3a) rate per session, over all records and over the scenario subset."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, fastpath_view

    emit(fastpath_view(api.fastpath(a.inputs())), fmt)


@stats_command("tests", "sides")
def stats_tests(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Table 13: Clopper–Pearson, Mann–Whitney, Cohen's d, Shapiro–Wilk, Fisher."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, tests_view

    emit(tests_view(api.paper_tests(a.inputs(), a.sides())), fmt)


@stats_command("discrepancies", "sides")
def stats_discrepancies(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Every number of the paper recomputed from the logs: agrees or differs, and why."""
    from sasctl.stats import api
    from sasctl.views.stats import discrepancies_view, emit

    emit(discrepancies_view(api.checks(a.inputs(), a.sides())), fmt)


DpiOpt = Annotated[int, _opt("--dpi", help="PNG resolution (dots per inch).", metavar="N")]
PdfOpt = Annotated[bool, _flag("--pdf", help="Also write each figure as PDF.")]


def check_dpi(dpi: int) -> int:
    """--dpi within what matplotlib renders sensibly."""
    if not 30 <= dpi <= 1200:
        raise UsageError(f"--dpi {dpi}: choose between 30 and 1200")
    return dpi


@stats_command("rates", "sides")
def stats_rates(a: StatsArgs, fmt: FormatOpt = Format.table) -> None:
    """Every k/n rate of the tables with its exact (Clopper–Pearson) 95% interval."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, rates_view

    emit(rates_view(api.rates(a.inputs(), a.sides())), fmt)


@stats_command("figures", "sides")
def stats_figures(a: StatsArgs, out: OutOpt, dpi: DpiOpt = 150, pdf: PdfOpt = False) -> None:
    """Figures 8–11 as PNG and SVG (and PDF) in --out."""
    from sasctl.render import out as say
    from sasctl.stats import api
    from sasctl.stats.figures import FigureOptions

    opts = FigureOptions(check_dpi(dpi), pdf)
    for f in api.figures(a.inputs(), out, a.sides(), opts):
        say(f"{', '.join(str(p) for p in f.files)}: {f.caption}")


@stats_command("sensitivity")
def stats_sensitivity(
    a: StatsArgs,
    digest_dir: DigestDirOpt = None,
    old_digests: OldDigestsOpt = None,
    out: Annotated[
        Path | None, _opt("--out", help="Write the heat map here.", metavar="DIR")
    ] = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Sweep the Step-0 threshold and the promotion criteria with the real resolver/extractor."""
    from sasctl.stats import api
    from sasctl.views.stats import emit_sensitivity

    digests = _digest_dir(digest_dir, old_digests, required=True)
    emit_sensitivity(api.sweep(a.inputs(), digests, out), fmt)


def _digest_dir(new: Path | None, old: Path | None, required: bool = False) -> Path:
    """`--digest-dir` (or the deprecated `--digests`)."""
    value: Path | None = _deprecated(new, old, "--digests", "--digest-dir")
    if value is None and required:
        raise UsageError("--digest-dir DIR is required (the directory holding the digests)")
    return value  # type: ignore[return-value]


@stats_command("report", "sides")
def stats_report(
    a: StatsArgs,
    out: OutOpt,
    digest_dir: DigestDirOpt = None,
    old_digests: OldDigestsOpt = None,
    html: Annotated[
        bool, _flag("--html", help="Also write report.html: one self-contained page.")
    ] = False,
    dpi: DpiOpt = 150,
    pdf: PdfOpt = False,
) -> None:
    """One Markdown report (and HTML page): every table, test, figure and the discrepancy list."""
    from sasctl.render import out as say
    from sasctl.render import warn
    from sasctl.stats import api
    from sasctl.stats.figures import FigureOptions

    digests = _deprecated(digest_dir, old_digests, "--digests", "--digest-dir")
    from sasctl.views.stats import report_tables

    opts = FigureOptions(check_dpi(dpi), pdf)
    r = api.report(a.inputs(), out, report_tables, digests, a.sides(), opts, html)
    if r.warning:
        warn(r.warning)
    n_diff = sum(1 for c in r.checks if c.status == "differs")
    page = f" (and {r.html})" if r.html else ""
    say(
        f"{r.report}{page}: {len(r.figures)} figures, {len(r.checks)} checks, "
        f"{n_diff} discrepancies"
    )


# ── memory: extract, digest, refresh (§5.2-5.6) ──────────────────────────────────────────────
PlatformsOpt = Annotated[
    str | None,
    _opt("--platforms", help="Per-platform breakdown and M4 files.", metavar="ID,ID"),
]
MinFreqOpt = Annotated[
    int | None,
    _opt("--min-frequency", help="Promotion: min frequency (policy: 3).", metavar="N"),
]
MinConsOpt = Annotated[
    float | None,
    _opt("--min-consistency", help="Promotion: min consistency (0.80).", metavar="SHARE"),
]
MinL3bOpt = Annotated[
    int | None,
    _opt("--min-l3b", help="Promotion: min L3b resolutions to the node (1).", metavar="N"),
]


def _memory_dir(memory: Path | None, old: Path | None, old_flag: str) -> Path:
    value: Path | None = _deprecated(memory, old, old_flag, "--memory")
    if value is None:
        raise UsageError("--memory DIR is required (the memory directory)")
    return value


@app.command(cls=PlainCommand)
def extract(
    logs: LogsArg,
    memory: MemoryOpt = None,
    old_out: Annotated[Path | None, _hidden("--out")] = None,
    platforms: PlatformsOpt = None,
    env: EnvOpt = None,
    memory_format: Annotated[
        str, _opt("--memory-format", help="How to store M1..M5.", metavar="jsonl|parquet")
    ] = "jsonl",
    min_frequency: MinFreqOpt = None,
    min_consistency: MinConsOpt = None,
    min_l3b: MinL3bOpt = None,
    jobs: JobsOpt = None,
    quiet: QuietOpt = False,
    fmt: FormatOpt = Format.table,
) -> None:
    """Extract the memory files M1..M5 from audit logs (snapshot rebuild)."""
    _progress(quiet, fmt)
    from sasctl.audit.warm import start_readers

    out_dir = _memory_dir(memory, old_out, "extract --out")  # a usage error starts no worker
    start_readers(logs, jobs)  # the workers import polars while this process does
    from sasctl.env import load_env
    from sasctl.extract import MemoryFormat, run_extract
    from sasctl.extract.model import options_from
    from sasctl.fileio import stdin_as_file
    from sasctl.views.memory import show_extract

    e = load_env(env)
    opts = options_from(e.policy.promotion, platforms, min_frequency, min_consistency, min_l3b)
    stored = MemoryFormat.parse(memory_format)
    with stdin_as_file(logs) as paths:
        done = run_extract(paths, out_dir, e, opts, stored, bundled=env is None, jobs=jobs)
        show_extract(done, fmt)


@app.command(cls=PlainCommand)
def export(
    logs: LogsArg,
    out_dir: Annotated[
        Path, _opt("--out", help="Dataset directory (created, or added to).", metavar="DIR")
    ],
    quiet: QuietOpt = False,
    fmt: FormatOpt = Format.table,
) -> None:
    """Add audit logs to a Hive-partitioned parquet dataset (platform_id=/date=), idempotently."""
    _progress(quiet, fmt)
    from sasctl.audit.dataset import export_logs
    from sasctl.fileio import stdin_as_file
    from sasctl.views.memory import show_export

    with stdin_as_file(logs) as paths:
        show_export(export_logs(paths, out_dir), fmt)


@app.command(cls=PlainCommand)
def digest(
    memory: MemoryOpt = None,
    memory_dir: Annotated[Path | None, typer.Argument(hidden=True)] = None,
    out_file: Annotated[
        Path | None,
        _opt("--out", help="Digest file (default DIR/memory_digest.json).", metavar="FILE"),
    ] = None,
    diff: Annotated[
        tuple[Path, Path] | None,
        _opt("--diff", help="Compare two digest files.", metavar="OLD NEW"),
    ] = None,
    generated_at: Annotated[
        str | None,
        _opt("--generated-at", help="Timestamp to write (default: latest task).",
             metavar="ISO8601"),
    ] = None,
    budget: Annotated[
        int, _opt("--budget", help="Size budget in characters.", metavar="N")
    ] = 2000,
    fmt: FormatOpt = Format.table,
) -> None:  # fmt: skip
    """Compile the digest of a memory directory (prints MD5 and size), or diff two digests."""
    from sasctl.digest.run import digest_or_diff
    from sasctl.views.memory import show_diff, show_digest

    where = memory if memory_dir is None else _deprecated(memory, memory_dir, "digest DIR",
                                                          "digest --memory DIR")  # fmt: skip
    result = digest_or_diff(where, out_file, diff, generated_at, budget)
    if isinstance(result, tuple):
        show_digest(*result, fmt)
    else:
        show_diff(result, fmt)


@app.command(cls=PlainCommand)
def refresh(
    logs: LogsArg,
    memory: MemoryOpt = None,
    skip_invalid: Annotated[
        bool, _flag("--skip-invalid", help="Drop invalid records instead of stopping.")
    ] = False,
    platforms: PlatformsOpt = None,
    env: EnvOpt = None,
    quiet: QuietOpt = False,
    fmt: FormatOpt = Format.table,
) -> None:
    """Validate, back up, extract, compile, diff and record in the ledger (§5.6)."""
    _progress(quiet, fmt)
    from sasctl.env import load_env
    from sasctl.extract.model import options_from
    from sasctl.fileio import stdin_as_file
    from sasctl.refresh import refresh as run_refresh
    from sasctl.views.memory import show_refresh

    memory_dir = _memory_dir(memory, None, "")
    e = load_env(env)
    opts = options_from(e.policy.promotion, platforms)
    with stdin_as_file(logs) as paths:
        show_refresh(run_refresh(paths, memory_dir, e, opts, skip_invalid), fmt)


# -- resolve and replay (issue 3) ---------------------------------------------------------------


@app.command(cls=PlainCommand)
def monitor(
    logdir: Annotated[Path, typer.Argument(help="Directory of audit logs (or one log).")],
    once: Annotated[
        bool, typer.Option("--once", help="Print the current state and exit (cron, CI).")
    ] = False,
    csv_file: Annotated[
        Path | None, typer.Option("--csv", help="Append one row per decision to this CSV file.")
    ] = None,
    interval: Annotated[
        float, typer.Option("--interval", help="Poll interval in seconds where inotify is absent.")
    ] = 1.0,
    vlm_timeout: Annotated[
        float, typer.Option("--vlm-timeout", help="Flag VLM calls longer than this (seconds).")
    ] = 120.0,
    scenarios: Annotated[
        Path | None, typer.Option("--scenarios", help="Scenario patterns (default: bundled).")
    ] = None,
    fmt: Annotated[
        Format, typer.Option("--format", "-f", help="table (live view) | json (JSON Lines)")
    ] = Format.table,
) -> None:
    """Follow growing audit logs: per-platform decisions, fast path, latency, anomalies."""
    from sasctl.errors import UsageError
    from sasctl.views.monitor import show_monitor

    if fmt not in (Format.table, Format.json):
        raise UsageError(f"--format {fmt.value}: monitor prints table or json (use --csv FILE)")
    show_monitor(
        logdir,
        once=once,
        as_json=fmt is Format.json,
        csv_path=csv_file,
        interval=interval,
        vlm_timeout_s=vlm_timeout,
        scenarios=scenarios,
    )


@app.command(cls=PlainCommand)
def resolve(
    instruction: Annotated[
        str | None,
        typer.Argument(help='The instruction, e.g. "go to lab_cb204" (or a pipe).',
                       metavar="INSTRUCTION"),
    ] = None,
    pose: PoseOpt = None,
    digest: Annotated[
        Path | None,
        _opt("--digest", help="Compiled memory digest: enables Step 0.", metavar="FILE"),
    ] = None,
    explain: Annotated[bool, _flag("--explain", help="Show what each step saw.")] = False,
    file: Annotated[
        Path | None,
        _opt("--file", help="Instructions, one per line ('#' comments; '-' = stdin).",
             metavar="FILE"),
    ] = None,
    env: EnvOpt = None,
    threshold: Annotated[
        float | None,
        _opt("--threshold", help="Step 0 Jaccard threshold (policy: 0.6).", metavar="J"),
    ] = None,
    cascade: CascadeOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:  # fmt: skip
    """Resolve instructions with the L3a cascade (Algorithm 1): one, a file, or a pipe."""
    from sasctl.resolve.batch import read_instructions, run_resolve
    from sasctl.views.resolve import show_resolutions

    if instruction is not None and file is not None:
        raise UsageError("give an INSTRUCTION or --file, not both")
    ask = "give an INSTRUCTION, --file FILE, or pipe instructions in"
    piped = instruction is None and file is None
    if piped and sys.stdin.isatty():
        raise UsageError(ask)
    if piped:
        file = Path("-")  # `cat instructions.txt | sasctl resolve` is `--file -`
    texts = read_instructions(file) if file is not None else [instruction or ""]
    if piped and not texts:
        raise UsageError(f"no instructions on stdin; {ask}")
    run = run_resolve(
        texts, pose_option(pose, "--pose"), digest, env, threshold, explain,
        None if cascade is None else cascade.value,
    )  # fmt: skip
    show_resolutions(run, fmt, explain)


@app.command(cls=PlainCommand)
def replay(
    logs: LogArg,
    digest_dir: DigestDirOpt = None,
    old_digests: OldDigestsOpt = None,
    env: EnvOpt = None,
    cascade: ReplayCascadeOpt = CascadeChoice.paper,
    quiet: QuietOpt = False,
    fmt: FormatOpt = Format.table,
) -> None:
    """Re-resolve every logged decision with the digest its startup loaded (exit 1: disagree)."""
    _progress(quiet, fmt)
    from sasctl.env import load_env
    from sasctl.replay.run import replay as run_replay
    from sasctl.views.replay import show_replay

    digests = _digest_dir(digest_dir, old_digests, required=True)
    report = run_replay(logs, digests, load_env(env), cascade.value)
    show_replay(report, fmt)
    raise typer.Exit(0 if report.failures == 0 else 1)


# -- config ---------------------------------------------------------------------------------
config_app = typer.Typer(
    cls=PlainGroup,
    help="Defaults from sasctl.toml, the user config and SASCTL_*.",
    no_args_is_help=True,
)
app.add_typer(config_app, name="config")


@config_app.command("show", cls=PlainCommand)
def config_show(fmt: FormatOpt = Format.table) -> None:
    """Every configurable value in effect and where it came from (flags override all of it)."""
    from sasctl.views.config import show_config

    show_config(_config(), fmt)


_CONFIG: list[Config] = []


def _config() -> Config:
    """The config of this run (read once)."""
    if not _CONFIG:
        from sasctl.config import load_config

        _CONFIG.append(load_config())
    return _CONFIG[0]


def _only(args: list[str]) -> typer.Typer:
    """The app holding only the command (or group) `args` names, else the whole app.

    typer builds every registered command's click parameters, evaluating each annotation,
    before it runs one: with 29 commands that was most of `sasctl resolve`'s start-up. The
    root's own flags (`--help`, `--version`) and an unknown name (whose error lists the
    commands) get the whole app.
    """
    name = args[0] if args and not args[0].startswith("-") else None
    commands = [
        c
        for c in app.registered_commands
        if name == (c.name or typer.main.get_command_name(getattr(c.callback, "__name__", "")))
    ]
    groups = [g for g in app.registered_groups if g.name == name]
    if not commands and not groups:
        return app
    only = copy.copy(app)
    only.registered_commands, only.registered_groups = commands, groups
    return only


def _spelling(args: list[str]) -> Callable[[str], str]:
    """`spell`, plus where the value came from when the command line did not give the option:
    `SASCTL_JOBS=0` is reported as `--jobs (from SASCTL_JOBS) 0: …`, not as a flag never typed."""
    values = _CONFIG[0].values if _CONFIG else {}

    def spell_here(name: str) -> str:
        flag, v = spell(name), values.get(name)
        if v is None or _given(name, args):
            return flag
        return f"{flag} (from {v.source.partition(' ')[2]})"

    return spell_here


def _given(name: str, args: list[str]) -> bool:
    """Whether `args` spell the option whose parameter is `name` (any command: one name per
    concept, so its spellings are the same wherever it occurs)."""
    spellings: set[str] = set()
    todo: list[Any] = [typer.main.get_command(_only(args))]  # on the error path only
    while todo:
        cmd = todo.pop()
        todo.extend(getattr(cmd, "commands", {}).values())
        for p in cmd.params:
            if p.name == name:
                spellings.update(getattr(p, "opts", ()), getattr(p, "secondary_opts", ()))
    return any(
        a == o or a.startswith(o + "=") or (len(o) == 2 and a.startswith(o))
        for a in args
        for o in spellings
        if o.startswith("-")
    )


def entry() -> None:
    """The console script and `python -m sasctl`: `main` in a process of its own."""
    main(own_process=True)


def main(argv: list[str] | None = None, *, own_process: bool = False) -> None:
    """The command line: every error is one line on stderr and an exit code (SystemExit)."""
    from typer._click.exceptions import ClickException  # typer's vendored click

    from sasctl import progress

    args = sys.argv[1:] if argv is None else argv
    own = own_process
    try:
        progress.enable(False)  # each command that shows progress turns it on (`_progress`)
        _CONFIG.clear()
        defaults = _config().default_map()
        code = _only(args)(args=args, prog_name="sasctl", standalone_mode=False,
                           default_map=defaults)  # fmt: skip
    except ClickException as err:
        # Usage mistakes (unknown option, missing argument) in the same one-line form as ours;
        # `sasctl` or a group without a command printed its help already.
        if err.__class__.__name__ != "NoArgsIsHelpError":
            ctx = getattr(err, "ctx", None)
            see = f" (see `{ctx.command_path} --help`)" if ctx is not None else ""
            sys.stderr.write(f"error: {err.format_message()}{see}\n")
        _leave(err.exit_code, own)
    except SasctlError as err:
        sys.stderr.write(f"error: {visible(err.render(_spelling(args)))}\n")
        _leave(err.exit_code, own)
    except OSError as err:
        # An output path that cannot be written (read-only, a file where a directory should
        # be, a full disk): the path and the reason on one line, like any other bad input.
        # polars raises OSErrors with no filename whose text ends with the path itself.
        if err.filename is not None:
            said = f"{err.filename}: {err.strerror or err}"
        else:
            said = (str(err).strip().splitlines() or [type(err).__name__])[0]
        sys.stderr.write(f"error: {visible(said)}\n")
        _leave(EXIT_USAGE, own)
    except (KeyboardInterrupt, typer.Abort):
        sys.stderr.write("error: interrupted\n")
        _leave(EXIT_INTERRUPTED, own)
    except Exception as err:
        # A --jobs worker killed (out of memory, a signal): one line, not a traceback. (The
        # pool's module is loaded if it raised; not imported here, at every start-up.)
        futures = sys.modules.get("concurrent.futures")
        if futures is None or not isinstance(err, futures.BrokenExecutor):
            raise
        sys.stderr.write(f"error: a worker process died ({visible(str(err))}); try --jobs 1\n")
        _leave(EXIT_RUNTIME, own)
    if code == EXIT_INTERRUPTED:
        sys.stderr.write("error: interrupted\n")
    _leave(code or 0, own)


def _leave(code: int, own: bool) -> NoReturn:
    """Exit with `code`; a process of its own (`entry`) skips the interpreter's teardown if
    nothing needs it (in-process callers, the tests among them, get SystemExit).

    Teardown frees every module and object one by one: ~15 ms of a 110 ms `sasctl resolve`.
    What it does that matters is done here first: the atexit handlers run (multiprocessing's,
    logging's, weakref finalizers) and stdout and stderr are flushed. While another thread is
    alive, or if flushing fails (a closed pipe), the normal exit runs instead, as before.
    """
    import atexit
    import os
    import threading

    if own and threading.active_count() == 1:
        try:
            atexit._run_exitfuncs()
            sys.stdout.flush()
            sys.stderr.flush()
        except BaseException:  # the normal exit reports it as it always did
            sys.exit(code)
        os._exit(code)
    sys.exit(code)
