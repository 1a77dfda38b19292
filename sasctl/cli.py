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
