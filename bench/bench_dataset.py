"""`sasctl extract DATASET` and `sasctl stats ... DATASET` out of core, against DuckDB.

`python -m bench dataset`. The dataset is the exported fixture sessions A-C (165 decisions)
replicated to 10,000,000 x SASCTL_BENCH_SCALE decisions (default 0.1: 1,000,000): each copy is
one more day of the two robots' work (about 30,000 decisions a day), its rows renamed to their
own log file (`audit_....jsonl#k`) so file:line stays unique. It is generated once under
$SASCTL_BENCH_TMP (default the system temp directory; never in the repository) and reused.
Each contender runs SASCTL_BENCH_ROUNDS times (default 3) in a fresh subprocess, timed as a
whole process, with its peak RSS (VmHWM):

- sasctl: `run_extract` on the dataset (M1-M4 streaming group-bys, M5 day by day);
- collected: the frame collected first (`read_logs`, as extract did before), then the same
  extractors and writer on it: what the lazy plan replaces;
- duckdb: `fixtures/sql/fleet_counts.sql` (M5 tasks by platform, M3 evidence by method) over the
  same parquet files: two counts, not a memory snapshot, so a floor rather than a like-for-like.

- stats funnel / tests / report: `sasctl stats funnel|tests DATASET --format json` and
  `sasctl stats report DATASET --out DIR` (every table, test, figure and check; no sweep), each
  a whole process;
- duckdb funnel: the inclusion funnel's counts (per scenario, per outside instruction, per
  session group) as one SQL query, the scenario patterns of `scenarios.json` as regexes over
  the instruction normalised in SQL: what an analyst would write; its counts are checked equal
  to `stats funnel`'s in the first round.

Each copy's logs keep their own names, so the dataset holds as many logs as a real export of
that history (about one per ten decisions). Several logs share a part (one per platform and
day; one part per log would be a million files at 10,000,000 decisions), and each part's footer
lists their keys (`sasctl.logs`), as a compacted export would.

The first round checks that sasctl and the collected path wrote byte-identical memory files.
`python -m bench.bench_dataset --skip-collected` leaves the collected path out (at 10,000,000
decisions it would need about 15 GB); `--only extract` or `--only stats` runs one half.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import polars as pl

from bench import table
from bench.bench_extract import peak_rss_mb

ROOT = Path(__file__).resolve().parent.parent
SQL = ROOT / "fixtures" / "sql" / "fleet_counts.sql"
LOGS = ROOT / "fixtures" / "dataset" / "data"
PER_DAY = 30_000
DAY_S = 86_400
START = 1_767_225_600.0  # 2026-01-01T00:00:00Z
CONTENDERS = ("sasctl", "collected", "duckdb")
STATS = ("stats funnel", "stats tests", "stats report", "duckdb funnel")
SCENARIOS = ROOT / "sasctl" / "stats" / "scenarios.json"


def scratch() -> Path:
    """Where the generated dataset lives (outside the repository)."""
    return Path(os.environ.get("SASCTL_BENCH_TMP", tempfile.gettempdir())) / "sasctl_bench"


def _seed(base: Path) -> Path:
    """The fixture sessions A-C exported once: the rows every day is made of."""
    from sasctl.audit.dataset import export_logs

    seed = base / "seed"
    if not (seed / "_sasctl_dataset.json").is_file():
        export_logs([LOGS / s for s in ("session_a", "session_b", "session_c")], seed)
    return seed


def generate(n: int) -> Path:
    """A dataset of about `n` decisions (whole copies of the seed), generated once."""
    base = scratch()
    out = base / f"dataset_{n}"
    want = {"n": n, "per_day": PER_DAY, "version": 2}
    stamp = out / "BENCH.json"
    if stamp.is_file() and json.loads(stamp.read_text()) == want:
        return out
    from sasctl.audit.dataset import LOGS_KEY, part_key

    shutil.rmtree(out, ignore_errors=True)
    seed = _seed(base)
    t0 = time.perf_counter()
    rows = pl.read_parquet(seed / "decisions", hive_partitioning=True).drop("date")
    copies = max(1, round(PER_DAY / rows.height))  # copies of the seed per day
    days = max(1, round(n / (copies * rows.height)))
    lo, hi = rows["timestamp"].min(), rows["timestamp"].max()
    assert isinstance(lo, float) and isinstance(hi, float)
    # Each copy keeps its rows' order in time, squeezed into one day.
    squeezed = rows.with_columns(
        frac=(pl.col("timestamp") - lo) / (hi - lo) * (DAY_S - 1), file=pl.col("file")
    )
    k = pl.DataFrame({"k": list(range(copies))}, schema={"k": pl.Int64})
    for day in range(days):
        batch = squeezed.join(k, how="cross").with_columns(
            file=pl.col("file") + "#" + (pl.col("k") + day * copies).cast(pl.String),
            timestamp=START + day * DAY_S + pl.col("frac") + pl.col("k") * 1e-3,
        )
        date = time.strftime("%Y-%m-%d", time.gmtime(START + day * DAY_S))
        for (platform,), part in batch.partition_by("platform_id", as_dict=True).items():
            where = out / "decisions" / f"platform_id={platform}" / f"date={date}"
            where.mkdir(parents=True, exist_ok=True)
            logs = part.select("file", "session_id").unique().sort("file", "session_id")
            keys = [part_key(Path(f), sid) for f, sid in logs.iter_rows()]
            part.drop("platform_id", "frac", "k").with_columns(
                time=(pl.col("timestamp") * 1e6).cast(pl.Int64).cast(pl.Datetime("us", "UTC"))
            ).write_parquet(
                where / "part-bench.parquet",
                compression="zstd",
                metadata={LOGS_KEY: json.dumps(keys)},
            )
    shutil.copytree(seed / "startups", out / "startups")
    shutil.copy(seed / "_sasctl_dataset.json", out / "_sasctl_dataset.json")
    size = sum(p.stat().st_size for p in out.rglob("*.parquet"))
    print(
        f"generated {days * copies * rows.height:,} decisions ({days} days x {copies} copies of "
        f"{rows.height}), {size / 1e6:.0f} MB parquet, {time.perf_counter() - t0:.1f} s",
        flush=True,
    )
    stamp.write_text(json.dumps(want))
    return out


def funnel_sql(dataset: str) -> str:
    """The inclusion funnel as one DuckDB query: the scenario patterns over the instruction
    normalised as sasctl normalises ASCII text (lower case, `_` and punctuation to spaces)."""
    patterns = json.loads(SCENARIOS.read_text())["scenarios"]
    text = (
        r"trim(regexp_replace(regexp_replace(lower(instruction), '[^a-z0-9\s]|_', ' ', 'g'), "
        r"'\s+', ' ', 'g'))"
    )
    cases = " ".join(f"WHEN regexp_matches(t, '{p['pattern']}') THEN '{p['id']}'" for p in patterns)
    return f"""
WITH d AS (
  SELECT session_group, instruction, {text} AS t
  FROM read_parquet('{dataset}/decisions/*/*/*.parquet', hive_partitioning = true)
), c AS (SELECT session_group, instruction, CASE {cases} END AS scenario FROM d)
SELECT scenario, CASE WHEN scenario IS NULL THEN instruction END AS outside, session_group,
       count(*) AS n
FROM c GROUP BY ALL"""


def _funnel_counts(rows: list[tuple[object, ...]]) -> dict[tuple[str, str], int]:
    """(scenario or outside instruction, session group) -> decisions, from DuckDB's rows."""
    out: dict[tuple[str, str], int] = {}
    for scenario, outside, group, n in rows:
        label = scenario if scenario is not None else outside
        if label is not None and group is not None:
            key = (str(label), str(group))
            out[key] = out.get(key, 0) + int(str(n))
    return out


def _sasctl_funnel_counts(doc: list[dict[str, object]]) -> dict[tuple[str, str], int]:
    groups = [k for k in doc[0] if k not in ("row_type", "label", "total")]
    return {
        (str(r["label"]), g): int(str(r[g]))
        for r in doc
        if r["row_type"] in ("scenario_classified", "outside_scenario_subset")
        for g in groups
        if r[g]
    }


def child(which: str, dataset: str, out: str) -> None:
    """Run one contender in this process; print its decision count and peak RSS as JSON."""
    if which.startswith("stats"):
        from sasctl.cli import main

        command = which.split()[1]
        argv = ["stats", command, dataset]
        argv += ["--out", out, "--quiet"] if command == "report" else ["--format", "json"]
        Path(out).mkdir(parents=True, exist_ok=True)
        with (Path(out) / "stdout").open("w") as fh, contextlib.redirect_stdout(fh):
            try:
                main(argv)
            except SystemExit as done:
                if done.code not in (0, 1, None):  # 1: some paper numbers differ (the checks)
                    raise
        print(json.dumps({"decisions": 0, "rss_mb": peak_rss_mb()}))
        return
    if which == "duckdb funnel":
        import duckdb

        rows = duckdb.sql(funnel_sql(dataset)).fetchall()
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "counts.json").write_text(
            json.dumps(sorted([*k, n] for k, n in _funnel_counts(rows).items()))
        )
        print(json.dumps({"decisions": sum(int(str(r[3])) for r in rows), "rss_mb": peak_rss_mb()}))
        return
    if which == "duckdb":
        import duckdb

        sql = SQL.read_text().replace("work/audit", dataset)
        counts = [dict(duckdb.sql(q).fetchall()) for q in sql.split(";") if "SELECT" in q]
        n = sum(counts[0].values())
    else:
        from sasctl.env import default_env
        from sasctl.extract import ExtractOptions, run_extract

        env = default_env()
        opts = ExtractOptions(env.policy.promotion)
        if which == "sasctl":
            n = run_extract([dataset], Path(out), env, opts).decisions
        else:
            from sasctl.audit import read_logs
            from sasctl.extract.files import MemoryFormat
            from sasctl.extract.frame import USED
            from sasctl.extract.run import extract_memory
            from sasctl.extract.write import write_memory

            log = read_logs([dataset], columns=USED)
            write_memory(extract_memory(log, env, opts), Path(out), MemoryFormat.jsonl)
            n = log.decisions.height
    print(json.dumps({"decisions": n, "rss_mb": peak_rss_mb()}))


def _out(base: Path, which: str) -> Path:
    return base / f"out_{re.sub(r'[^a-z]+', '_', which)}"


def _check_funnel(base: Path) -> None:
    """DuckDB's funnel counts are stats funnel's (the baseline computes the same thing)."""
    doc = json.loads((_out(base, "stats funnel") / "stdout").read_text())
    ours = _sasctl_funnel_counts(doc)
    raw = json.loads((_out(base, "duckdb funnel") / "counts.json").read_text())
    theirs = {(a, b): n for a, b, n in raw}
    if ours != theirs:
        diff = sorted(set(ours.items()) ^ set(theirs.items()))[:6]
        raise AssertionError(f"DuckDB's funnel differs from sasctl's: {diff}")


def _run(which: str, dataset: Path, out: Path) -> tuple[float, float, int]:
    shutil.rmtree(out, ignore_errors=True)
    code = (
        f"from bench.bench_dataset import child; child({which!r}, {str(dataset)!r}, {str(out)!r})"
    )
    t0 = time.perf_counter()
    p = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - t0
    if p.returncode:
        raise RuntimeError(f"{which} failed: {p.stderr.strip().splitlines()[-1:]}")
    result = json.loads(p.stdout.strip().splitlines()[-1])
    return wall, float(result["rss_mb"]), int(result["decisions"])


def _digests(d: Path) -> dict[str, str]:
    out = {}
    for f in sorted(d.iterdir()):
        h = hashlib.md5()
        with f.open("rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        out[f.name] = h.hexdigest()
    return out


def main(argv: list[str]) -> None:
    """Generate the dataset, run every contender, print the table and record the rows."""
    ap = argparse.ArgumentParser(prog="bench_dataset")
    ap.add_argument(
        "--skip-collected",
        action="store_true",
        help="leave out the collected frame (about 1.5 GB per million decisions)",
    )
    ap.add_argument("--only", choices=("extract", "stats"), help="run one half")
    a = ap.parse_args(argv)
    scale, rounds = table.scale(), table.rounds()
    dataset = generate(round(10_000_000 * scale))
    base = scratch()
    if a.only != "extract":
        _stats(dataset, base, rounds, scale)
    if a.only == "stats":
        return
    contenders = [c for c in CONTENDERS if not (a.skip_collected and c == "collected")]

    def same_memory() -> None:
        if "collected" in contenders:
            ours, theirs = _digests(base / "out_sasctl"), _digests(base / "out_collected")
            if ours != theirs:
                raise AssertionError(f"lazy and collected memory differ: {ours} vs {theirs}")

    walls, rss, n = _rounds(contenders, rounds, dataset, base, same_memory)
    _print(f"extract DATASET, {n:,} decisions, {rounds} rounds, scale {scale}", walls, rss)
    others = [c for c in contenders if c != "sasctl"]
    name = f"extract DATASET: {n:,} decisions"
    table.record(
        table.Row(name, "s", table.Stat.of(walls["sasctl"]),
                  {c: table.Stat.of(walls[c]) for c in others})
    )  # fmt: skip
    table.record(
        table.Row(f"{name}, peak RSS", "MB", table.Stat.of(rss["sasctl"]),
                  {c: table.Stat.of(rss[c]) for c in others})
    )  # fmt: skip


Samples = dict[str, list[float]]


def _rounds(
    contenders: Sequence[str], rounds: int, dataset: Path, base: Path, check: Callable[[], None]
) -> tuple[Samples, Samples, int]:
    """Each contender once a round, interleaved; `check` after the first round's outputs."""
    walls: Samples = {c: [] for c in contenders}
    rss: Samples = {c: [] for c in contenders}
    n = 0
    for r in range(rounds):
        for c in contenders:
            wall, mb, k = _run(c, dataset, _out(base, c))
            n = k or n
            walls[c].append(wall)
            rss[c].append(mb)
        if r == 0:
            check()
    return walls, rss, n


def _print(title: str, walls: Samples, rss: Samples) -> None:
    width = max(len(c) for c in walls)
    print(f"\n{title}")
    print(f"{'contender':{width}} {'process s (min-max)':>24} {'peak RSS MB (min-max)':>24}")
    for c in walls:
        print(
            f"{c:{width}} {table.cell(table.Stat.of(walls[c]), 's'):>24} "
            f"{table.cell(table.Stat.of(rss[c]), 'MB'):>24}"
        )


def _stats(dataset: Path, base: Path, rounds: int, scale: float) -> None:
    """The stats commands on the dataset against DuckDB's funnel query."""
    walls, rss, n = _rounds(STATS, rounds, dataset, base, lambda: _check_funnel(base))
    _print(f"stats DATASET, {n:,} decisions, {rounds} rounds, scale {scale}", walls, rss)
    duck = {"duckdb funnel": table.Stat.of(walls["duckdb funnel"])}
    duck_mb = {"duckdb funnel": table.Stat.of(rss["duckdb funnel"])}
    for c in STATS[:3]:
        name = f"{c} DATASET: {n:,} decisions"
        base_s, base_mb = (duck, duck_mb) if c == "stats funnel" else ({}, {})
        table.record(table.Row(name, "s", table.Stat.of(walls[c]), base_s))
        table.record(table.Row(f"{name}, peak RSS", "MB", table.Stat.of(rss[c]), base_mb))


if __name__ == "__main__":
    main(sys.argv[1:])
