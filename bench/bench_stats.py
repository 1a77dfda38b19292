"""`sasctl stats report` end to end on a synthetic fleet, against a polars + matplotlib script.

`python -m bench stats`. The corpus: 1,000,000 x SASCTL_BENCH_SCALE decisions (default 0.1:
100,000) in 1,000 x scale files, half under `session_a/`, half under `session_b/` so the
paper's protocol selections find their records (bench/synth.py, generated once under
bench/_data/stats/ and reused). Every run is a fresh process, SASCTL_BENCH_ROUNDS times
(default 3), timed as a whole (interpreter start, imports, read, tables, tests, figures, write),
with its peak RSS from VmHWM:

- sasctl: `sasctl stats report LOGS --out DIR` (every table, test, figure, check), and the same
  with `--digest-dir` (plus the 74-setting sensitivity sweep, which re-resolves the logs);
- baseline: bench/baseline_stats.py, what an analyst would write instead: one polars scan of the
  fields the tables read, the published scenario patterns as regexes, the tables as group-bys,
  scipy's tests, Figures 8-11 with matplotlib, a Markdown file. No validation, no per-line errors,
  no sweep, so it is compared with the report without the sweep.

The issue's goal (1,000,000 decisions, scale 1.0): the report with the sweep in <= 60 s and
<= 1.5 GB peak RSS.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

from bench import table
from bench.bench_extract import peak_rss_mb
from bench.synth import write_synthetic_logs

DATA = Path(__file__).resolve().parent / "_data" / "stats"
ROOT = DATA.parents[2]
DIGESTS = ROOT / "fixtures" / "dataset" / "data" / "memory"
GOAL_S, GOAL_MB = 60.0, 1536.0  # at 1,000,000 decisions


def corpus(n: int, files: int) -> Path:
    """`n` decisions in `files` logs under session_a/ and session_b/, generated once."""
    root = DATA / f"report_{n}"
    marker = root / f".n{n}"
    if not marker.exists():
        shutil.rmtree(root, ignore_errors=True)
        t0 = time.perf_counter()
        for i, group in enumerate(("session_a", "session_b")):
            write_synthetic_logs(root / group / "audits", n // 2, seed=10 + i, files=files // 2)
        marker.touch()
        print(f"generated {n:,} decisions in {files:,} files, {time.perf_counter() - t0:.0f} s")
    return root


def child(which: str, logs: str, out: str) -> None:
    """Run one contender in this process; print its peak RSS as JSON."""
    if which == "baseline":
        from bench.baseline_stats import report

        report(Path(logs), Path(out))
    else:
        from sasctl.cli import main

        argv = ["stats", "report", logs, "--out", out, "--quiet"]
        if which == "sasctl+sweep":
            argv += ["--digest-dir", str(DIGESTS)]
        try:
            main(argv)
        except SystemExit as done:
            if done.code not in (0, None):
                raise
    print(json.dumps({"rss_mb": peak_rss_mb()}))


def _run(which: str, logs: Path) -> tuple[float, float]:
    """(process seconds, peak RSS MB) of one fresh-process run."""
    out = DATA / f"out_{which}"
    shutil.rmtree(out, ignore_errors=True)
    code = f"from bench.bench_stats import child; child({which!r}, {str(logs)!r}, {str(out)!r})"
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode:
        raise RuntimeError(f"{which} exited {p.returncode}: {p.stderr.strip()[-2000:]}")
    return wall, float(json.loads(p.stdout.strip().splitlines()[-1])["rss_mb"])


def main(argv: list[str]) -> None:
    """Measure the three runs, print them and record the summary rows."""
    scale, rounds = table.scale(), table.rounds()
    n, files = round(1_000_000 * scale), max(2, round(1_000 * scale))
    logs = corpus(n, files)
    size = sum(p.stat().st_size for p in logs.rglob("*.jsonl"))
    print(f"{n:,} decisions in {files:,} files ({size / 1e6:.0f} MB), {rounds} rounds")
    runs = ("sasctl", "baseline", "sasctl+sweep")
    secs: dict[str, list[float]] = {r: [] for r in runs}
    rss: dict[str, list[float]] = {r: [] for r in runs}
    for _ in range(rounds):
        for r in runs:
            s, mb = _run(r, logs)
            secs[r].append(s)
            rss[r].append(mb)
    print(f"{'run':14} {'process s (min-max)':>24} {'peak RSS MB (min-max)':>26}")
    for r in runs:
        print(f"{r:14} {table.cell(table.Stat.of(secs[r]), 's'):>24} "
              f"{table.cell(table.Stat.of(rss[r]), 'MB'):>26}")  # fmt: skip
    base = "polars+matplotlib script"
    what = f"stats report, {n:,} decisions"
    for unit, got in (("s", secs), ("MB", rss)):
        label = "" if unit == "s" else " peak RSS"
        table.record(
            table.Row(
                f"{what}{label}",
                unit,
                table.Stat.of(got["sasctl"]),
                {base: table.Stat.of(got["baseline"])},
            )
        )
        goal = (
            f"goal at 1,000,000: <= {GOAL_S:.0f} s" if unit == "s" else f"goal <= {GOAL_MB:.0f} MB"
        )
        table.record(
            table.Row(
                f"{what} + sensitivity sweep{label}",
                unit,
                table.Stat.of(got["sasctl+sweep"]),
                note=goal,
            )
        )


if __name__ == "__main__":
    main(sys.argv[1:])
