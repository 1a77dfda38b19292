"""The `sasctl` command line: parse options, call one function, render its result.

Heavy libraries (polars, scipy, matplotlib) are imported inside commands so that
`sasctl resolve` starts fast.
"""

from __future__ import annotations

import sys
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from sasctl.errors import EXIT_USAGE, SasctlError
from sasctl.render import Format

if TYPE_CHECKING:
    from sasctl.env import Pose

app = typer.Typer(
    name="sasctl",
    help="The Semantic Autonomy Stack toolkit: resolve, run, validate, extract, digest, stats.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
env_app = typer.Typer(
    help="The robot's world: route graph, POIs, safety policy.", no_args_is_help=True
)
app.add_typer(env_app, name="env")

FormatOpt = Annotated[Format, typer.Option("--format", "-f", help="table | json | csv | md")]
EnvOpt = Annotated[
    Path | None,
    typer.Option("--env", help="Environment directory (default: bundled FIIR corridor)."),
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


@app.command()
def validate(
    paths: Annotated[list[str], typer.Argument(help="Audit logs: files, directories, globs.")],
    fmt: FormatOpt = Format.table,
) -> None:
    """Validate audit logs against schemas/audit_v2.json (exit 1 when any record is invalid)."""
    from sasctl.audit.validate import validate_paths
    from sasctl.views.validate import show_validation

    report = validate_paths(paths)
    show_validation(report, fmt)
    raise typer.Exit(0 if report.valid else 1)


@env_app.command("show")
def env_show(env: EnvOpt = None, fmt: FormatOpt = Format.table) -> None:
    """Nodes, edges and POIs by class of an environment."""
    from sasctl.env import load_env
    from sasctl.render import warn
    from sasctl.views.env import show_env

    e = load_env(env)
    for note in e.notes:
        warn(note)
    show_env(e, fmt)


@env_app.command("check")
def env_check(
    directory: Annotated[Path, typer.Argument(help="route_graph.geojson + POIs + policy.yaml")],
) -> None:
    """Load a user's map and report the first defect, or a one-line summary."""
    from sasctl.env import load_env
    from sasctl.render import out, warn

    e = load_env(directory)
    for note in e.notes:
        warn(note)
    out(
        f"{directory}: ok: {len(e.nodes)} nodes, {len(e.edges)} edges, "
        f"{len(e.pois)} POIs in {len(e.classes())} classes"
    )


@env_app.command("init")
def env_init(
    graph: Annotated[Path, typer.Argument(help="A Nav2 Route Server graph (GeoJSON).")],
    directory: Annotated[Path, typer.Argument(help="New map directory to create.")],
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


# -- run: the navigator (issue 6) ----------------------------------------------------------


class Backend(StrEnum):
    """`--backend` values."""

    sim = "sim"
    bridge = "bridge"
    nav2 = "nav2"


@app.command()
def run(
    platform: Annotated[str, typer.Option("--platform", help="Platform id, e.g. xplorer-b.")],
    digest: Annotated[
        Path | None, typer.Option("--digest", help="Compiled memory digest (read-only).")
    ] = None,
    logs: Annotated[Path, typer.Option("--logs", help="Directory for the audit log.")] = Path(
        "logs"
    ),
    file: Annotated[
        Path | None,
        typer.Option("--file", help="Instructions, one per line ('-' = stdin)."),
    ] = None,
    backend: Annotated[Backend, typer.Option("--backend", help="sim | bridge | nav2")] = (
        Backend.sim
    ),
    bridge_url: Annotated[
        str | None, typer.Option("--bridge-url", help="Robot context server, http://HOST:8080.")
    ] = None,
    bridge_path: Annotated[
        list[str] | None,
        typer.Option("--bridge-path", help="Endpoint path, NAME=/path (pose, camera, ...)."),
    ] = None,
    timeout: Annotated[
        float, typer.Option("--timeout", help="Seconds to wait for the robot per request.")
    ] = 5.0,
    vlm: Annotated[
        str,
        typer.Option(
            "--vlm",
            help="L3b model: none | ollama://HOST:PORT/MODEL | openai://HOST:PORT/MODEL "
            "(vLLM, llama.cpp, LM Studio) | replay:FILE (JSONL).",
        ),
    ] = "none",
    vlm_option: Annotated[
        list[str] | None,
        typer.Option(
            "--vlm-option",
            help="KEY=VALUE, repeatable: temperature, seed, num_ctx, num_predict, think, "
            "keep_alive (default 8h).",
        ),
    ] = None,
    vlm_timeout: Annotated[
        float, typer.Option("--vlm-timeout", help="Seconds to wait for one VLM reply.")
    ] = 120.0,
    vlm_concurrency: Annotated[
        int, typer.Option("--vlm-concurrency", help="VLM calls in flight in this process.")
    ] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Sim: random seed.")] = 0,
    miss_prob: Annotated[
        float | None,
        typer.Option("--miss-prob", help="Sim: probability a run is missed (default: measured)."),
    ] = None,
    realtime: Annotated[
        bool, typer.Option("--realtime", help="Sim: pace navigation in real time.")
    ] = False,
    start: Annotated[
        str | None, typer.Option("--start", help="Sim: start pose X,Y[,YAW] (default 0,0,0).")
    ] = None,
    images: Annotated[
        bool, typer.Option("--images/--no-images", help="Save start/finish camera frames.")
    ] = True,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No per-decision lines.")] = False,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Navigate: resolve, validate, drive, confirm and log each instruction (file, pipe, prompt)."""
    from sasctl.navigate.backends import BackendOptions
    from sasctl.navigate.instructions import instruction_source
    from sasctl.navigate.session import RunOptions, bridge_paths, run_session
    from sasctl.views.run import RunStatus, show_run_summary
    from sasctl.vlm.settings import parse_vlm_options

    status = RunStatus(quiet=quiet)
    opts = RunOptions(
        platform_id=platform,
        logs_dir=logs,
        digest=digest,
        env_dir=env,
        robot=BackendOptions(
            kind=backend.value,
            platform_id=platform,
            seed=seed,
            miss_prob=miss_prob,
            realtime=realtime,
            start=pose_option(start, "--start"),
            bridge_url=bridge_url,
            bridge_paths=bridge_paths(bridge_path or []),
            timeout_s=timeout,
        ),
        vlm=vlm,
        vlm_timeout_s=vlm_timeout,
        vlm_concurrency=vlm_concurrency,
        vlm_settings=parse_vlm_options(vlm_option or []),
        save_images=images,
    )
    try:
        summary = run_session(opts, instruction_source(file), progress=status, notify=status.note)
    finally:
        status.stop()
    show_run_summary(summary, fmt)


# ---- vlm: L3b prompts and endpoints (issue 7) ------------------------------------------------
vlm_app = typer.Typer(
    help="L3b vision-language model: show prompts, check an endpoint, serve a fake Ollama.",
    no_args_is_help=True,
)
app.add_typer(vlm_app, name="vlm")


@vlm_app.command("prompt")
def vlm_prompt(
    instruction: Annotated[str | None, typer.Argument(help="The operator's instruction.")] = None,
    digest: Annotated[
        Path | None, typer.Option("--digest", help="Compiled digest for the memory prefix.")
    ] = None,
    pose: Annotated[str, typer.Option("--pose", help="Robot pose X,Y[,YAW].")] = "0,0,0",
    no_image: Annotated[
        bool, typer.Option("--no-image", help="Word the prompt as if no camera frame is attached.")
    ] = False,
    confirm: Annotated[
        int | None, typer.Option("--confirm", help="Show the confirmation prompt for this node.")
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


@vlm_app.command("check")
def vlm_check(
    spec: Annotated[
        str,
        typer.Argument(help="ollama://HOST:PORT/MODEL, openai://HOST:PORT/MODEL or replay:FILE"),
    ],
    timeout: Annotated[float, typer.Option("--vlm-timeout", help="Seconds.")] = 10.0,
    fmt: FormatOpt = Format.table,
) -> None:
    """Check that a VLM endpoint answers and has the model pulled."""
    from sasctl.navigate.inspect import check_vlm
    from sasctl.views.vlm import show_check

    show_check(check_vlm(spec, timeout), fmt)


@vlm_app.command("fake-ollama")
def vlm_fake_ollama(
    script: Annotated[Path, typer.Argument(help="JSONL replies (the replay format).")],
    port: Annotated[int, typer.Option("--port", help="0 picks a free port.")] = 0,
    model: Annotated[list[str] | None, typer.Option("--model", help="Models it has.")] = None,
    parallel: Annotated[int, typer.Option("--parallel", help="Inference slots.")] = 1,
    delay: Annotated[
        float, typer.Option("--delay", help="Seconds of 'inference' for entries without delay_s.")
    ] = 0.0,
) -> None:
    """Serve a scripted Ollama on 127.0.0.1 until Ctrl-C (for demos and offline trials)."""
    from sasctl.vlm.fake_ollama import serve

    serve(
        script, port=port, models=tuple(model or ["qwen3.5:4b"]), parallel=parallel, delay_s=delay
    )


# ---------------------------------------------------------------- sasctl stats (issue 5)
stats_app = typer.Typer(
    help="The paper's tables, statistical tests, figures and report, from the audit logs.",
    no_args_is_help=True,
)
app.add_typer(stats_app, name="stats")
LogsArg = Annotated[list[str], typer.Argument(help="Audit logs: files, directories, globs.")]
ScenariosOpt = Annotated[
    Path | None,
    typer.Option("--scenarios", help="Scenario pattern file (default: the shipped one)."),
]
SessionOpt = Annotated[
    str | None,
    typer.Option("--session", help="Session group (e.g. session_b); `all` for every session."),
]
PlatformOpt = Annotated[
    str | None, typer.Option("--platform", help="platform_id (e.g. xplorer-b); `all` for any.")
]
# The L3b-versus-L3a commands (latency, tests, discrepancies, figures, report) compare two
# selections; these override the scenario file's `learning` (L3b) and `transfer` (L3a) entries,
# so logs written by `sasctl run` into any directory can be analysed.
L3bSessionOpt = Annotated[
    str | None,
    typer.Option("--l3b-session", help="L3b side's session group (default session_a); `all`."),
]
L3bPlatformOpt = Annotated[
    str | None,
    typer.Option("--l3b-platform", help="L3b side's platform_id (default xplorer-c); `all`."),
]
L3aSessionOpt = Annotated[
    str | None,
    typer.Option("--l3a-session", help="L3a side's session group (default session_b); `all`."),
]
L3aPlatformOpt = Annotated[
    str | None,
    typer.Option("--l3a-platform", help="L3a side's platform_id (default xplorer-b); `all`."),
]
OutOpt = Annotated[Path, typer.Option("--out", help="Output directory.")]
DigestsOpt = Annotated[
    Path | None,
    typer.Option("--digests", help="Directory of the digests the startups loaded (by MD5)."),
]


@stats_app.command("funnel")
def stats_funnel(
    logs: LogsArg, scenarios: ScenariosOpt = None, env: EnvOpt = None, fmt: FormatOpt = Format.table
) -> None:
    """Inclusion funnel: logged decisions, per-scenario and outside counts per session."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, funnel_view

    emit(funnel_view(api.funnel(api.Inputs(logs, scenarios, env))), fmt)


@stats_app.command("learning")
def stats_learning(
    logs: LogsArg,
    session: SessionOpt = None,
    platform: PlatformOpt = None,
    scenario: Annotated[str | None, typer.Option("--scenario", help="Scenario id.")] = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Table 10: each decision of one instruction on one platform; mean ± SD, consistency."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, learning_view

    result = api.learning(api.Inputs(logs, scenarios, env), session, platform, scenario)
    emit(learning_view(result), fmt)


@stats_app.command("transfer")
def stats_transfer(
    logs: LogsArg,
    session: SessionOpt = None,
    platform: PlatformOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Table 11: per scenario N, method, target, accuracy, resolve ms, navigation success."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, transfer_view

    emit(transfer_view(api.transfer(api.Inputs(logs, scenarios, env), session, platform)), fmt)


@stats_app.command("concurrent")
def stats_concurrent(
    logs: LogsArg,
    session: SessionOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Table 12: concurrent pairs, one decision per robot, and the shared-digest check."""
    from sasctl.stats import api
    from sasctl.views.stats import concurrent_view, emit

    emit(concurrent_view(api.concurrent(api.Inputs(logs, scenarios, env), session)), fmt)


@stats_app.command("latency")
def stats_latency(
    logs: LogsArg,
    l3b_session: L3bSessionOpt = None,
    l3b_platform: L3bPlatformOpt = None,
    l3a_session: L3aSessionOpt = None,
    l3a_platform: L3aPlatformOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Fig. 10 table: L3b VLM time against L3a M3 resolve time, and the speedup."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, latency_view

    sides = api.Sides(l3b_session, l3b_platform, l3a_session, l3a_platform)
    emit(latency_view(api.latency(api.Inputs(logs, scenarios, env), sides)), fmt)


@stats_app.command("fastpath")
def stats_fastpath(
    logs: LogsArg, scenarios: ScenariosOpt = None, env: EnvOpt = None, fmt: FormatOpt = Format.table
) -> None:
    """Fast-path (L3a) rate per session, over all records and over the scenario subset."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, fastpath_view

    emit(fastpath_view(api.fastpath(api.Inputs(logs, scenarios, env))), fmt)


@stats_app.command("tests")
def stats_tests(
    logs: LogsArg,
    l3b_session: L3bSessionOpt = None,
    l3b_platform: L3bPlatformOpt = None,
    l3a_session: L3aSessionOpt = None,
    l3a_platform: L3aPlatformOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Table 13: Clopper–Pearson, Mann–Whitney, Cohen's d, Shapiro–Wilk, Fisher."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, tests_view

    sides = api.Sides(l3b_session, l3b_platform, l3a_session, l3a_platform)
    emit(tests_view(api.paper_tests(api.Inputs(logs, scenarios, env), sides)), fmt)


@stats_app.command("discrepancies")
def stats_discrepancies(
    logs: LogsArg,
    l3b_session: L3bSessionOpt = None,
    l3b_platform: L3bPlatformOpt = None,
    l3a_session: L3aSessionOpt = None,
    l3a_platform: L3aPlatformOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Every number of the paper recomputed from the logs: agrees or differs, and why."""
    from sasctl.stats import api
    from sasctl.views.stats import discrepancies_view, emit

    sides = api.Sides(l3b_session, l3b_platform, l3a_session, l3a_platform)
    emit(discrepancies_view(api.checks(api.Inputs(logs, scenarios, env), sides)), fmt)


DpiOpt = Annotated[int, typer.Option("--dpi", help="PNG resolution (dots per inch).")]
PdfOpt = Annotated[bool, typer.Option("--pdf", help="Also write each figure as PDF.")]


def check_dpi(dpi: int) -> int:
    """--dpi within what matplotlib renders sensibly."""
    from sasctl.errors import UsageError

    if not 30 <= dpi <= 1200:
        raise UsageError(f"--dpi {dpi}: choose between 30 and 1200")
    return dpi


@stats_app.command("rates")
def stats_rates(
    logs: LogsArg,
    l3b_session: L3bSessionOpt = None,
    l3b_platform: L3bPlatformOpt = None,
    l3a_session: L3aSessionOpt = None,
    l3a_platform: L3aPlatformOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Every k/n rate of the tables with its exact (Clopper–Pearson) 95% interval."""
    from sasctl.stats import api
    from sasctl.stats.rates import rates
    from sasctl.stats.results import compute
    from sasctl.views.stats import emit, rates_view

    sides = api.Sides(l3b_session, l3b_platform, l3a_session, l3a_platform)
    res = compute(api.Inputs(logs, scenarios, env).analysis(), sides)
    emit(rates_view(rates(res)), fmt)


@stats_app.command("figures")
def stats_figures(
    logs: LogsArg,
    out: OutOpt,
    l3b_session: L3bSessionOpt = None,
    l3b_platform: L3bPlatformOpt = None,
    l3a_session: L3aSessionOpt = None,
    l3a_platform: L3aPlatformOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    dpi: DpiOpt = 150,
    pdf: PdfOpt = False,
) -> None:
    """Figures 8–11 as PNG and SVG (and PDF) in --out."""
    from sasctl.render import out as say
    from sasctl.stats import api
    from sasctl.stats.figures import FigureOptions

    sides = api.Sides(l3b_session, l3b_platform, l3a_session, l3a_platform)
    opts = FigureOptions(check_dpi(dpi), pdf)
    for f in api.figures(api.Inputs(logs, scenarios, env), out, sides, opts):
        say(f"{', '.join(str(p) for p in f.files)}: {f.caption}")


@stats_app.command("sensitivity")
def stats_sensitivity(
    logs: LogsArg,
    digests: Annotated[
        Path, typer.Option("--digests", help="Directory of the digests the startups loaded.")
    ],
    out: Annotated[Path | None, typer.Option("--out", help="Write the heat map here.")] = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Sweep the Step-0 threshold and the promotion criteria with the real resolver/extractor."""
    from sasctl.stats import api
    from sasctl.views.stats import emit_sensitivity

    emit_sensitivity(api.sweep(api.Inputs(logs, scenarios, env), digests, out), fmt)


@stats_app.command("report")
def stats_report(
    logs: LogsArg,
    out: OutOpt,
    digests: DigestsOpt = None,
    l3b_session: L3bSessionOpt = None,
    l3b_platform: L3bPlatformOpt = None,
    l3a_session: L3aSessionOpt = None,
    l3a_platform: L3aPlatformOpt = None,
    scenarios: ScenariosOpt = None,
    env: EnvOpt = None,
    html: Annotated[
        bool, typer.Option("--html", help="Also write report.html: one self-contained page.")
    ] = False,
    dpi: DpiOpt = 150,
    pdf: PdfOpt = False,
) -> None:
    """One Markdown report (and HTML page): every table, test, figure and the discrepancy list."""
    from sasctl.render import out as say
    from sasctl.render import warn
    from sasctl.stats import api
    from sasctl.stats.figures import FigureOptions

    sides = api.Sides(l3b_session, l3b_platform, l3a_session, l3a_platform)
    from sasctl.views.stats import report_tables

    opts = FigureOptions(check_dpi(dpi), pdf)
    r = api.report(api.Inputs(logs, scenarios, env), out, report_tables, digests, sides, opts, html)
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
    typer.Option(
        "--platforms", help="Per-platform breakdown and M4 files, e.g. xplorer-b,xplorer-c."
    ),
]
MinFreqOpt = Annotated[
    int | None, typer.Option("--min-frequency", help="Promotion: min frequency (policy: 3).")
]
MinConsOpt = Annotated[
    float | None, typer.Option("--min-consistency", help="Promotion: min consistency (0.80).")
]
MinL3bOpt = Annotated[
    int | None, typer.Option("--min-l3b", help="Promotion: min L3b resolutions to the node (1).")
]


@app.command()
def extract(
    paths: Annotated[list[str], typer.Argument(help="Audit logs: files, directories, globs.")],
    out_dir: Annotated[Path, typer.Option("--out", help="Memory directory to write M1..M5 to.")],
    platforms: PlatformsOpt = None,
    env: EnvOpt = None,
    memory_format: Annotated[
        str, typer.Option("--format", help="jsonl (canonical) | parquet")
    ] = "jsonl",
    min_frequency: MinFreqOpt = None,
    min_consistency: MinConsOpt = None,
    min_l3b: MinL3bOpt = None,
) -> None:
    """Extract the memory files M1..M5 from audit logs (snapshot rebuild)."""
    from sasctl.env import load_env
    from sasctl.extract import MemoryFormat, run_extract
    from sasctl.extract.model import options_from
    from sasctl.views.memory import show_extract

    e = load_env(env)
    opts = options_from(e.policy.promotion, platforms, min_frequency, min_consistency, min_l3b)
    fmt = MemoryFormat.parse(memory_format)
    show_extract(run_extract(paths, out_dir, e, opts, fmt), Format.table)


@app.command()
def export(
    paths: Annotated[list[str], typer.Argument(help="Audit logs: files, directories, globs.")],
    out_dir: Annotated[
        Path, typer.Option("--out", help="Dataset directory (created, or added to).")
    ],
) -> None:
    """Add audit logs to a Hive-partitioned parquet dataset (platform_id=/date=), idempotently."""
    from sasctl.audit.dataset import export_logs
    from sasctl.views.memory import show_export

    show_export(export_logs(paths, out_dir))


@app.command()
def digest(
    memory_dir: Annotated[
        Path | None, typer.Argument(help="Memory directory holding M1..M5.")
    ] = None,
    out_file: Annotated[
        Path | None, typer.Option("--out", help="Digest file (default MEMDIR/memory_digest.json).")
    ] = None,
    diff: Annotated[
        tuple[Path, Path] | None, typer.Option("--diff", help="Compare two digests: OLD NEW.")
    ] = None,
    generated_at: Annotated[
        str | None,
        typer.Option("--generated-at", help="Timestamp to write (default: latest task)."),
    ] = None,
    budget: Annotated[int, typer.Option("--budget", help="Size budget in characters.")] = 2000,
    fmt: FormatOpt = Format.table,
) -> None:
    """Compile the digest of a memory directory (prints MD5 and size), or diff two digests."""
    from sasctl.digest.run import digest_or_diff
    from sasctl.views.memory import show_diff, show_digest

    result = digest_or_diff(memory_dir, out_file, diff, generated_at, budget)
    if isinstance(result, tuple):
        show_digest(*result, fmt)
    else:
        show_diff(result, fmt)


@app.command()
def refresh(
    paths: Annotated[list[str], typer.Argument(help="Audit logs: files, directories, globs.")],
    memory_dir: Annotated[Path, typer.Option("--memory", help="The memory directory to refresh.")],
    skip_invalid: Annotated[
        bool, typer.Option("--skip-invalid", help="Drop invalid records instead of stopping.")
    ] = False,
    platforms: PlatformsOpt = None,
    env: EnvOpt = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Validate, back up, extract, compile, diff and record in the ledger (§5.6)."""
    from sasctl.env import load_env
    from sasctl.extract.model import options_from
    from sasctl.refresh import refresh as run_refresh
    from sasctl.views.memory import show_refresh

    e = load_env(env)
    opts = options_from(e.policy.promotion, platforms)
    show_refresh(run_refresh(paths, memory_dir, e, opts, skip_invalid), fmt)


# -- resolve (issue 3) --------------------------------------------------------------------------


@app.command()
def resolve(
    instruction: Annotated[
        str | None, typer.Argument(help='The instruction, e.g. "go to lab_cb204".')
    ] = None,
    pose: Annotated[
        str | None, typer.Option("--pose", help="Robot pose x,y[,yaw] (map frame), for Step 6.")
    ] = None,
    digest: Annotated[
        Path | None, typer.Option("--digest", help="Compiled memory digest: enables Step 0.")
    ] = None,
    explain: Annotated[bool, typer.Option("--explain", help="Show what each step saw.")] = False,
    file: Annotated[
        Path | None, typer.Option("--file", help="Instructions, one per line ('#' comments).")
    ] = None,
    replay: Annotated[
        Path | None, typer.Option("--replay", help="Re-resolve every decision of these logs.")
    ] = None,
    digests: Annotated[
        Path | None, typer.Option("--digests", help="With --replay: directory of digest files.")
    ] = None,
    env: EnvOpt = None,
    threshold: Annotated[
        float | None, typer.Option("--threshold", help="Step 0 Jaccard threshold (policy: 0.6).")
    ] = None,
    fmt: FormatOpt = Format.table,
) -> None:
    """Resolve instructions with the L3a cascade (Algorithm 1), or replay logged decisions."""
    from sasctl.resolve.batch import check_inputs

    mode = check_inputs(instruction, file, replay, digests, pose, digest, explain)
    if mode == "replay":
        from sasctl.env import load_env
        from sasctl.replay.run import replay as run_replay
        from sasctl.views.replay import show_replay

        assert replay is not None and digests is not None
        report = run_replay(replay, digests, load_env(env))
        show_replay(report, fmt)
        raise typer.Exit(0 if report.failures == 0 else 1)
    from sasctl.resolve.batch import read_instructions, run_resolve
    from sasctl.views.resolve import show_resolutions

    texts = read_instructions(file) if file is not None else [instruction or ""]
    run = run_resolve(texts, pose_option(pose, "--pose"), digest, env, threshold, explain)
    show_resolutions(run, fmt, explain)


def main() -> None:
    """Console-script entry point: a SasctlError becomes one line on stderr and an exit code."""
    try:
        app(standalone_mode=True)
    except SasctlError as err:
        sys.stderr.write(f"sasctl: error: {err}\n")
        sys.exit(err.exit_code)
    except OSError as err:
        # An output path that cannot be written (read-only, a file where a directory should
        # be, a full disk): the path and the reason on one line, like any other bad input.
        where = err.filename if err.filename is not None else "output"
        sys.stderr.write(f"sasctl: error: {where}: {err.strerror or err}\n")
        sys.exit(EXIT_USAGE)
    except KeyboardInterrupt:
        sys.stderr.write("sasctl: interrupted\n")
        sys.exit(130)
