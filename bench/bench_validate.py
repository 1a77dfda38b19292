"""`sasctl validate` throughput on 100,000 synthetic decision records (issue 2, item 6).

sasctl: schema compiled once, fastjsonschema per record type, jsonschema only for the rejected.
Baseline, same run: jsonschema Draft 2020-12, also compiled once, `iter_errors` on every record
(the straightforward implementation), timed on the first files and reported as records/s.
"""

from __future__ import annotations

import time
from pathlib import Path

import jsonschema
import orjson

from bench.synth import write_synthetic_logs
from sasctl.audit.discover import discover
from sasctl.audit.schema import audit_schema, violations
from sasctl.audit.validate import validate_paths

DATA = Path(__file__).resolve().parent / "_data" / "validate_100k"
N = 100_000
BASELINE_FILES = 10  # 10,000 records: enough for a stable rate, short enough to wait for


def _corpus() -> list[Path]:
    marker = DATA / f".n{N}"
    if not marker.exists():
        write_synthetic_logs(DATA, N, seed=2, files=100)
        marker.touch()
    return discover([DATA])


def _baseline(files: list[Path]) -> tuple[int, float]:
    validator = jsonschema.Draft202012Validator(audit_schema())
    n = 0
    t0 = time.perf_counter()
    for f in files:
        for line in f.read_bytes().splitlines():
            if line.strip():
                list(validator.iter_errors(orjson.loads(line)))
                n += 1
    return n, time.perf_counter() - t0


def main(argv: list[str]) -> None:
    """Print records/s for sasctl and the baseline, and their ratio."""
    files = _corpus()
    size = sum(f.stat().st_size for f in files)
    violations({"_type": "decision"})  # compile outside the timed region, as the CLI does once
    t0 = time.perf_counter()
    report = validate_paths([DATA])
    dt = time.perf_counter() - t0
    records = sum(report.records.values())
    assert report.valid and report.records["decision"] == N
    rate = records / dt
    n_base, dt_base = _baseline(files[:BASELINE_FILES])
    base_rate = n_base / dt_base
    print(f"corpus: {len(files)} files, {records} records ({N} decisions), {size / 1e6:.0f} MB")
    print(f"sasctl validate : {dt:6.2f} s  {rate:10,.0f} records/s  (target >= 20,000)")
    print(f"baseline        : {dt_base:6.2f} s  {base_rate:10,.0f} records/s  ({n_base} records)")
    print(f"ratio           : {rate / base_rate:.1f}x")
