"""The `sasctl` command line: parse options, call one function, render its result.

Heavy libraries (polars, scipy, matplotlib) are imported inside commands so that
`sasctl resolve` starts fast.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from sasctl.errors import SasctlError
from sasctl.render import Format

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
    from sasctl.views.env import show_env

    show_env(load_env(env), fmt)


@env_app.command("check")
def env_check(
    directory: Annotated[Path, typer.Argument(help="route_graph.geojson + POIs + policy.yaml")],
) -> None:
    """Load a user's map and report the first defect, or a one-line summary."""
    from sasctl.env import load_env
    from sasctl.render import out

    e = load_env(directory)
    out(
        f"{directory}: ok: {len(e.nodes)} nodes, {len(e.edges)} edges, "
        f"{len(e.pois)} POIs in {len(e.classes())} classes"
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
OutOpt = Annotated[Path, typer.Option("--out", help="Output directory.")]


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
    logs: LogsArg, scenarios: ScenariosOpt = None, env: EnvOpt = None, fmt: FormatOpt = Format.table
) -> None:
    """Fig. 10 table: L3b VLM time against L3a M3 resolve time, and the speedup."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, latency_view

    emit(latency_view(api.latency(api.Inputs(logs, scenarios, env))), fmt)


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
    logs: LogsArg, scenarios: ScenariosOpt = None, env: EnvOpt = None, fmt: FormatOpt = Format.table
) -> None:
    """Table 13: Clopper–Pearson, Mann–Whitney, Cohen's d, Shapiro–Wilk, Fisher."""
    from sasctl.stats import api
    from sasctl.views.stats import emit, tests_view

    emit(tests_view(api.paper_tests(api.Inputs(logs, scenarios, env))), fmt)


@stats_app.command("discrepancies")
def stats_discrepancies(
    logs: LogsArg, scenarios: ScenariosOpt = None, env: EnvOpt = None, fmt: FormatOpt = Format.table
) -> None:
    """Every number of the paper recomputed from the logs: agrees or differs, and why."""
    from sasctl.stats import api
    from sasctl.views.stats import discrepancies_view, emit

    emit(discrepancies_view(api.checks(api.Inputs(logs, scenarios, env))), fmt)


@stats_app.command("figures")
def stats_figures(
    logs: LogsArg, out: OutOpt, scenarios: ScenariosOpt = None, env: EnvOpt = None
) -> None:
    """Figures 8–11 as PNG and SVG in --out."""
    from sasctl.render import out as say
    from sasctl.stats import api

    for f in api.figures(api.Inputs(logs, scenarios, env), out):
        say(f"{', '.join(str(p) for p in f.files)}: {f.caption}")


@stats_app.command("report")
def stats_report(
    logs: LogsArg, out: OutOpt, scenarios: ScenariosOpt = None, env: EnvOpt = None
) -> None:
    """One Markdown report: every table, test, figure and the discrepancy list."""
    from sasctl.render import out as say
    from sasctl.stats import api

    r = api.report(api.Inputs(logs, scenarios, env), out)
    n_diff = sum(1 for c in r.checks if c.status == "differs")
    say(f"{r.report}: {len(r.figures)} figures, {len(r.checks)} checks, {n_diff} discrepancies")


def main() -> None:
    """Console-script entry point: a SasctlError becomes one line on stderr and an exit code."""
    try:
        app(standalone_mode=True)
    except SasctlError as err:
        sys.stderr.write(f"sasctl: error: {err}\n")
        sys.exit(err.exit_code)
    except KeyboardInterrupt:
        sys.stderr.write("sasctl: interrupted\n")
        sys.exit(130)
