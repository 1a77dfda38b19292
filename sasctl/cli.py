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
    from sasctl.navigate.batch import check_inputs

    mode = check_inputs(instruction, file, replay, digests, pose, digest, explain)
    if mode == "replay":
        from sasctl.env import load_env
        from sasctl.navigate.replay import replay as run_replay
        from sasctl.views.replay import show_replay

        assert replay is not None and digests is not None
        report = run_replay(replay, digests, load_env(env))
        show_replay(report, fmt)
        raise typer.Exit(0 if report.failures == 0 else 1)
    from sasctl.navigate.batch import parse_pose, read_instructions, run_resolve
    from sasctl.views.resolve import show_resolutions

    texts = read_instructions(file) if file is not None else [instruction or ""]
    run = run_resolve(texts, parse_pose(pose) if pose else None, digest, env, threshold)
    show_resolutions(run, fmt, explain)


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
