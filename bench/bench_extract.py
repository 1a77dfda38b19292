"""Extract on two fleet layouts: sasctl against DuckDB, polars and pure-Python baselines.

`python -m bench extract [--skip-python]`; `python -m bench.bench_extract --streaming` runs
sasctl alone on ten hard-linked copies of the big layout (10,000,000 decisions at scale 1), for
the memory goal. Layouts (sizes times SASCTL_BENCH_SCALE, default
0.1; 1.0 is the issue's): "big files" 1,000,000 decisions in 1,000 files, and "small files"
100,000 decisions in 10,000 files of 3-48 lines (the real logs' spread). Every contender runs
in a fresh subprocess on the same files (bench/_data/, generated once by bench/synth.py and
reused), SASCTL_BENCH_ROUNDS times (default 3), timed as a whole process (interpreter start,
imports, read, compute, write):

- sasctl: `run_extract` with a worker process per core (the CLI's default `--jobs`), M1..M5
  written as JSONL; its peak RSS is the parent's (each worker holds one unit of at most 32 MB
  of logs and its frames on top);
- duckdb / polars: a query computing M3 and M5 only (bench/baseline_columnar.py); their files
  are checked equal to sasctl's, record for record, in the first round;
- python: the pure-Python extractor (bench/baseline_extract.py, json.loads per line).

Reported: median process seconds (min-max), the process tree's CPU seconds (a lower bound, see
`_run`: what a contender costs whatever the machine's load), peak RSS (the process's VmHWM) and
the process tree's peak (sampled; the pool's workers included); per-file overhead is the
small-file layout's sasctl time per file beyond the fixed cost (1 decision in 1 file) and the
big layout's time per decision.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import orjson

from bench import table
from bench.synth import write_synthetic_logs

DATA = Path(__file__).resolve().parent / "_data"
ROOT = DATA.parent.parent
PLATFORMS = ("xplorer-b", "xplorer-c")
CONTENDERS = ("sasctl", "duckdb", "polars", "python")
CHECKED = ("M3_operator_preferences.jsonl", "M5_task_history.jsonl")


def layouts(scale: float) -> list[tuple[str, int, int, bool]]:
    """(name, decisions, files, uneven) of the two layouts at this scale."""
    big = (max(1, round(1_000 * scale)), round(1_000_000 * scale))
    small = (max(1, round(10_000 * scale)), round(100_000 * scale))
    return [
        (f"{big[1]:,} decisions in {big[0]:,} files", big[1], big[0], False),
        (f"{small[1]:,} decisions in {small[0]:,} files of 3-48 lines", small[1], small[0], True),
    ]


def dataset(n: int, files: int, uneven: bool = False, seed: int = 0) -> Path:
    """The synthetic logs for this size, generated once."""
    d = DATA / f"extract_{n}_{files}_{seed}{'_uneven' if uneven else ''}"
    stamp = d / "MANIFEST.json"
    want = {"n": n, "files": files, "seed": seed, "uneven": uneven}
    if stamp.is_file() and json.loads(stamp.read_text()) == want:
        return d
    shutil.rmtree(d, ignore_errors=True)
    t0 = time.perf_counter()
    paths = write_synthetic_logs(d, n, seed=seed, files=files, uneven=uneven)
    size = sum(p.stat().st_size for p in paths)
    print(
        f"generated {n} decisions in {files} files, {size / 1e9:.2f} GB, "
        f"{time.perf_counter() - t0:.1f} s",
        flush=True,
    )
    stamp.write_text(json.dumps(want))
    return d


def child(which: str, logs: str, out: str) -> None:
    """Run one contender in this process and print its decisions and peak RSS as JSON."""
    if which == "sasctl":  # as `sasctl extract` runs it: its workers start first
        from sasctl.audit.warm import start_readers

        start_readers([logs], None)
    from sasctl.env import default_env

    env = default_env()
    if which == "sasctl":
        from sasctl.extract import ExtractOptions, run_extract

        opts = ExtractOptions(env.policy.promotion, PLATFORMS)
        n = run_extract([logs], Path(out), env, opts, jobs=None).decisions  # as the CLI
    elif which in ("duckdb", "polars"):
        from bench import baseline_columnar

        fn = getattr(baseline_columnar, f"extract_{which}")
        n = fn([logs], Path(out), env.policy.promotion)
    else:
        from bench.baseline_extract import extract_baseline, write_baseline

        mem = extract_baseline([logs], env)
        write_baseline(mem, Path(out))
        n = len(mem["M5_task_history"])
    print(json.dumps({"decisions": n, "rss_mb": peak_rss_mb()}), flush=True)
    if which == "sasctl":  # the console script's exit (cli._leave): no interpreter teardown
        import atexit

        atexit._run_exitfuncs()
        os._exit(0)


def peak_rss_mb() -> float:
    """This process's peak RSS. ru_maxrss survives exec (a child forked from a big parent
    reports the parent's size), so Linux's VmHWM, which is per address space, comes first."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def tree_sample(pid: int) -> tuple[float, dict[int, float]]:
    """The summed RSS (MB) of `pid` and all its descendants now, and each one's CPU seconds so
    far (user + system; Linux /proc; 0 and {} elsewhere)."""
    children: dict[int, list[int]] = {}
    cpu_of: dict[int, float] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
        cpu_of[int(stat.parent.name)] = (int(fields[11]) + int(fields[12])) / _TICK
    total, todo, cpu = 0, [pid], {}
    while todo:
        p = todo.pop()
        todo += children.get(p, [])
        if p in cpu_of:
            cpu[p] = cpu_of[p]
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
        except OSError:
            pass
    return total / 1024, cpu


@dataclass(frozen=True)
class Run:
    """One contender's fresh-process run."""

    wall: float  # process seconds
    rss: float  # peak RSS MB of the process (VmHWM)
    tree: float  # sampled peak RSS MB of the process tree (workers included)
    cpu: float  # CPU seconds of the process tree, a lower bound (see _run)
    decisions: int
    out: Path


def _command(which: str, logs: Path, out: Path) -> list[str]:
    """The fresh process that runs one contender (`child`)."""
    code = f"from bench.bench_extract import child; child({which!r}, {str(logs)!r}, {str(out)!r})"
    return [sys.executable, "-c", code]


def _run(which: str, logs: Path) -> Run:
    """One fresh-process run. The tree (the process, its pool workers and their server) is
    sampled every 0.2 s, so its peak RSS is a lower bound of the true one. Its CPU is the larger
    of two lower bounds: the rusage of the waited-for processes (the child, and whatever it
    waited for in turn) and the sum of each process's last sampled CPU (missing up to 0.2 s of
    each)."""
    out = DATA / f"out_{which}"
    shutil.rmtree(out, ignore_errors=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    with subprocess.Popen(
        _command(which, logs, out), cwd=ROOT, stdout=subprocess.PIPE, text=True
    ) as p:
        tree = 0.0
        cpu: dict[int, float] = {}
        while p.poll() is None:
            mb, seen = tree_sample(p.pid)
            tree = max(tree, mb)
            cpu.update(seen)
            time.sleep(0.2)
        stdout = p.stdout.read() if p.stdout else ""
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    waited = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if p.returncode:
        raise RuntimeError(f"{which} exited {p.returncode}")
    result = json.loads(stdout.strip().splitlines()[-1])
    rss = float(result["rss_mb"])
    return Run(wall, rss, max(tree, rss), max(waited, sum(cpu.values())),
               int(result["decisions"]), out)  # fmt: skip


def _records(path: Path) -> list[object]:
    return [orjson.loads(line) for line in path.read_bytes().splitlines()]


def _same(ours: Path, theirs: Path) -> None:
    for name in CHECKED:
        if _records(ours / name) != _records(theirs / name):
            raise AssertionError(f"{theirs / name} differs from sasctl's {ours / name}")


def copies(logs: Path, k: int) -> Path:
    """`k` copies of a layout as hard links (no disk): k times the decisions and files."""
    d = logs.with_name(f"{logs.name}_x{k}")
    if not (d / f"copy_{k - 1:02d}").is_dir():
        shutil.rmtree(d, ignore_errors=True)
        for i in range(k):
            (d / f"copy_{i:02d}").mkdir(parents=True)
            for f in sorted(logs.glob("*.jsonl")):
                (d / f"copy_{i:02d}" / f.name).hardlink_to(f)
    return d


def streaming(rounds: int, scale: float) -> None:
    """sasctl alone on 10x the big layout (10,000,000 decisions at scale 1): time and memory,
    against the goal of 2 GB, with the pool's workers counted (process-tree peak)."""
    _, n, files, uneven = layouts(scale)[0]
    logs = copies(dataset(n, files, uneven), 10)
    size = sum(p.stat().st_size for p in logs.rglob("*.jsonl"))
    print(f"\n{10 * n:,} decisions in {10 * files:,} files ({size / 1e9:.1f} GB), {rounds} rounds")
    runs = [_run("sasctl", logs) for _ in range(rounds)]
    assert all(r.decisions == 10 * n for r in runs)
    wall, rss, tree = (
        table.Stat.of([getattr(r, k) for r in runs]) for k in ("wall", "rss", "tree")
    )
    print(f"sasctl {table.cell(wall, 's')}, peak RSS {table.cell(rss, 'MB')}, "
          f"process tree {table.cell(tree, 'MB')} (goal <= 2,048 MB)")  # fmt: skip
    table.record(table.Row(f"extract process-tree peak RSS: {10 * n:,} decisions", "MB", tree))


def timeline(scale: float) -> None:
    """One sasctl run per layout with SASCTL_TIMELINE (sasctl/audit/timeline.py): when the
    workers start and deliver each unit, when reading ends, M1..M5 and the writes, counted
    from the moment the process was started."""
    for name, n, files, uneven in layouts(scale):
        logs = dataset(n, files, uneven)
        out = DATA / "out_sasctl"
        shutil.rmtree(out, ignore_errors=True)
        t0 = time.time()
        env = {**os.environ, "SASCTL_TIMELINE": repr(t0)}
        done = subprocess.run(
            _command("sasctl", logs, out), cwd=ROOT, env=env, capture_output=True, text=True
        )
        wall = time.time() - t0
        if done.returncode:
            raise RuntimeError(f"sasctl exited {done.returncode}: {done.stderr[-2000:]}")
        print(f"\n{name}: timeline (seconds since the process was started)")
        for line in done.stderr.splitlines():
            if line.startswith("timeline "):
                print("  " + line.removeprefix("timeline "))
        print(f"  {wall:8.3f} s  process exited")


def main(argv: list[str]) -> None:
    """Measure every contender on both layouts; print per-layout tables and record rows."""
    ap = argparse.ArgumentParser(prog="bench_extract")
    ap.add_argument("--skip-python", action="store_true", help="leave out the slow baseline")
    ap.add_argument(
        "--streaming", action="store_true", help="only sasctl on 10x the big layout (memory)"
    )
    ap.add_argument(
        "--timeline", action="store_true", help="one sasctl run per layout, its phases timed"
    )
    a = ap.parse_args(argv)
    scale, rounds = table.scale(), table.rounds()
    if a.streaming:
        streaming(rounds, scale)
        return
    if a.timeline:
        timeline(scale)
        return
    contenders = [c for c in CONTENDERS if not (a.skip_python and c == "python")]
    per_decision: float | None = None
    # What a process costs before the first file (interpreter, imports, writing empty memory).
    tiny = dataset(1, 1)
    fixed = table.Stat.of([_run("sasctl", tiny).wall for _ in range(rounds)]).median
    print(f"sasctl on 1 decision in 1 file (fixed cost): {fixed:.2f} s")
    for name, n, files, uneven in layouts(scale):
        logs = dataset(n, files, uneven)
        size = sum(p.stat().st_size for p in logs.glob("*.jsonl"))
        print(f"\n{name} ({size / 1e6:.0f} MB), {rounds} rounds, scale {scale}")
        walls: dict[str, list[float]] = {c: [] for c in contenders}
        rss: dict[str, list[float]] = {c: [] for c in contenders}
        trees: dict[str, list[float]] = {c: [] for c in contenders}
        cpus: dict[str, list[float]] = {c: [] for c in contenders}
        for r in range(rounds):
            for c in contenders:
                run = _run(c, logs)
                assert run.decisions == n, (c, run.decisions, n)
                walls[c].append(run.wall)
                rss[c].append(run.rss)
                trees[c].append(run.tree)
                cpus[c].append(run.cpu)
                if r == 0 and c in ("duckdb", "polars"):
                    _same(DATA / "out_sasctl", run.out)
        print(f"{'contender':10} {'process s (min-max)':>24} {'tree CPU s (min-max)':>24} "
              f"{'peak RSS MB':>12} {'tree MB':>8} {'dec/s':>10}")  # fmt: skip
        for c in contenders:
            s = table.Stat.of(walls[c])
            print(f"{c:10} {table.cell(s, 's'):>24} {table.cell(table.Stat.of(cpus[c]), 's'):>24} "
                  f"{max(rss[c]):>12.0f} {max(trees[c]):>8.0f} {n / s.median:>10,.0f}")  # fmt: skip
        ours = table.Stat.of(walls["sasctl"])
        base = {c: table.Stat.of(walls[c]) for c in contenders if c != "sasctl"}
        table.record(table.Row(f"extract: {name}", "s", ours, base))
        table.record(
            table.Row(
                f"extract peak RSS: {name}",
                "MB",
                table.Stat.of(rss["sasctl"]),
                {c: table.Stat.of(rss[c]) for c in contenders if c != "sasctl"},
            )
        )
        if uneven and per_decision is not None:
            over = (ours.median - fixed - per_decision * n) / files * 1000
            print(f"sasctl per-file overhead: {over:.2f} ms (target <= 0.5 ms)")
        elif not uneven:
            per_decision = (ours.median - fixed) / n


if __name__ == "__main__":
    main(sys.argv[1:])
