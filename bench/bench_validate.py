"""`sasctl validate` throughput against the loops a user would write instead.

`python -m bench validate`. Corpus: 1,000,000 x SASCTL_BENCH_SCALE synthetic decisions (default
100,000) in 1,000 x scale files. Contenders, SASCTL_BENCH_ROUNDS rounds each (median, min-max):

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


def _corpus(n: int, files: int) -> Path:
    d = DATA / f"validate_{n}_{files}"
    marker = d / ".complete"
    if not marker.exists():
        write_synthetic_logs(d, n, seed=2, files=files)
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


def main(argv: list[str]) -> None:
    """Print records/s for sasctl and each baseline, and record the summary row."""
    n_dec = round(1_000_000 * table.scale())
    d = _corpus(n_dec, max(1, round(1_000 * table.scale())))
    files = discover([d])
    size = sum(f.stat().st_size for f in files)
    print(f"load average at start: {_load()}")
    violations({"_type": "decision"})  # compile outside the timed region, as the CLI does once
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
    n_js, dt_js = _jsonschema_loop(files, JSONSCHEMA_RECORDS)
    print(f"corpus: {len(files)} files, {records} records ({n_dec} decisions), {size / 1e6:.0f} MB")
    baselines = {
        f"orjson+fastjsonschema ({n_fast:,} rec)": table.Stat.of(fast),
        f"jsonschema ({n_js:,} rec)": table.Stat.of([n_js / dt_js]),
    }
    case = f"{n_dec:,} decisions in {len(files):,} files"
    rows = [
        table.record(table.Row(f"validate: {case}", "rec/s", table.Stat.of(ours), baselines, True)),
        table.record(
            table.Row(f"validate --jobs 1: {case}", "rec/s", table.Stat.of(one), baselines, True)
        ),
    ]
    print(table.render(rows))
    print(f"load average at end: {_load()}")
    print("targets: >= 60,000 rec/s and >= 2x orjson+fastjsonschema (first row)")
