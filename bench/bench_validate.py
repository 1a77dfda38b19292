"""`sasctl validate` throughput against the loops a user would write instead.

`python -m bench validate`. Corpora: 1,000,000 x SASCTL_BENCH_SCALE synthetic decisions (default
100,000) in 1,000 x scale files, and 100,000 x scale in 10,000 x scale files of 3-48 lines (the
real logs' sizes). Contenders, SASCTL_BENCH_ROUNDS rounds each (median, min-max):

- sasctl: `validate_paths` with a worker process per core (the CLI's default `--jobs`), and
  with `--jobs 1` (one core, as the loops below);
- orjson + fastjsonschema: the whole schema compiled once, `orjson.loads` and the compiled
  validator on every line (what a competent user writes; it answers valid/invalid only, while
  sasctl also locates every error), timed on the first 100,000 records (a loop's rate does not
  change with the corpus, and at 1M it would take minutes a round);
- jsonschema: Draft 2020-12 compiled once, `iter_errors` on every record, timed on the first
  2,000 records only (it is ~20x slower) and reported as records/s.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import fastjsonschema
import jsonschema
import orjson

from bench import table
from bench.synth import write_synthetic_logs
from sasctl.audit.discover import discover
from sasctl.audit.schema import audit_schema, violations
from sasctl.audit.validate import validate_paths

DATA = Path(__file__).resolve().parent / "_data"
JSONSCHEMA_RECORDS = 2_000  # enough for a stable rate, short enough to wait for
LOOP_RECORDS = 100_000


def _corpus(n: int, files: int, uneven: bool = False) -> Path:
    d = DATA / f"validate_{n}_{files}{'_uneven' if uneven else ''}"
    marker = d / ".complete"
    if not marker.exists():
        write_synthetic_logs(d, n, seed=2, files=files, uneven=uneven)
        marker.touch()
    return d


def _fastjsonschema_loop(files: list[Path], limit: int) -> tuple[int, float]:
    validate = fastjsonschema.compile(audit_schema())
    n = bad = 0
    t0 = time.perf_counter()
    for f in files:
        for line in f.read_bytes().splitlines():
            if line.strip():
                try:
                    validate(orjson.loads(line))
                except fastjsonschema.JsonSchemaValueException:
                    bad += 1
                n += 1
        if n >= limit:
            break
    assert bad == 0, f"{bad} records rejected"
    return n, time.perf_counter() - t0


def _jsonschema_loop(files: list[Path], limit: int) -> tuple[int, float]:
    validator = jsonschema.Draft202012Validator(audit_schema())
    n = 0
    t0 = time.perf_counter()
    for f in files:
        for line in f.read_bytes().splitlines():
            if line.strip():
                list(validator.iter_errors(orjson.loads(line)))
                n += 1
                if n == limit:
                    return n, time.perf_counter() - t0
    return n, time.perf_counter() - t0


def _load() -> str:
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def _case(d: Path, n_dec: int, jsonschema_too: bool) -> list[table.Row]:
    """sasctl (a worker per core, and one process) against the loops on the logs under `d`."""
    files = discover([d])
    size = sum(f.stat().st_size for f in files)
    ours: list[float] = []
    one: list[float] = []
    fast: list[float] = []
    records = n_fast = 0
    for _ in range(table.rounds()):
        for jobs, into in ((None, ours), (1, one)):  # None: a worker per core, as the CLI
            t0 = time.perf_counter()
            report = validate_paths([d], jobs=jobs)
            dt = time.perf_counter() - t0
            records = sum(report.records.values())
            assert report.valid and report.records["decision"] == n_dec
            into.append(records / dt)
        n_fast, dt_fast = _fastjsonschema_loop(files, LOOP_RECORDS)
        fast.append(n_fast / dt_fast)
    print(f"corpus: {len(files)} files, {records} records ({n_dec} decisions), {size / 1e6:.0f} MB")
    baselines = {f"orjson+fastjsonschema ({n_fast:,} rec)": table.Stat.of(fast)}
    if jsonschema_too:
        n_js, dt_js = _jsonschema_loop(files, JSONSCHEMA_RECORDS)
        baselines[f"jsonschema ({n_js:,} rec)"] = table.Stat.of([n_js / dt_js])
    case = f"{n_dec:,} decisions in {len(files):,} files"
    return [
        table.record(table.Row(f"validate: {case}", "rec/s", table.Stat.of(ours), baselines, True)),
        table.record(
            table.Row(f"validate --jobs 1: {case}", "rec/s", table.Stat.of(one), baselines, True)
        ),
    ]


def main(argv: list[str]) -> None:
    """Print records/s for sasctl and each baseline on few big logs and on many small ones (the
    real logs' 3-48 lines), and record the summary rows."""
    print(f"load average at start: {_load()}")
    violations({"_type": "decision"})  # compile outside the timed region, as the CLI does once
    n_big, n_small = round(1_000_000 * table.scale()), round(100_000 * table.scale())
    rows = _case(_corpus(n_big, max(1, round(1_000 * table.scale()))), n_big, True)
    small = _corpus(n_small, max(1, round(10_000 * table.scale())), uneven=True)
    rows += _case(small, n_small, False)
    print(table.render(rows))
    print(f"load average at end: {_load()}")
    print("targets: >= 60,000 rec/s and >= 2x orjson+fastjsonschema (a worker per core)")
