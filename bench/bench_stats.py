"""`sasctl stats` on 100,000 synthetic decisions: every table and test, against reading alone.

Baseline, same run: `read_logs` on the same files — the cost every stats command pays before it
computes anything. The ratio says how much the classification, the tables and the tests add.
Second measurement: the sensitivity sweep (74 settings) on 10,000 decisions, reported as
re-resolutions per second.
"""

from __future__ import annotations

import time
from pathlib import Path

from bench.synth import write_synthetic_logs
from sasctl.audit import read_logs
from sasctl.env import default_env
from sasctl.stats.data import Analysis, analyse
from sasctl.stats.results import compute
from sasctl.stats.scenarios import classify_frame, load_scenarios
from sasctl.stats.sensitivity import CONSISTENCIES, FREQUENCIES, THRESHOLDS, sensitivity

DATA = Path(__file__).resolve().parent / "_data" / "stats"
DIGESTS = Path(__file__).resolve().parents[1] / "fixtures" / "dataset" / "data" / "memory"
N = 100_000
N_SWEEP = 10_000


def _corpus(name: str, n: int) -> Path:
    # Two session folders, so the protocol selections (session_a / session_b) find records.
    root = DATA / name
    marker = root / f".n{n}"
    if not marker.exists():
        for i, group in enumerate(("session_a", "session_b")):
            write_synthetic_logs(root / group / "audits", n // 2, seed=10 + i, files=50)
        marker.touch()
    return root


def main(argv: list[str]) -> None:
    """Print the time of reading alone, of reading + every table, and their ratio."""
    root = _corpus("tables_100k", N)
    read_logs([root])  # warm the page cache so neither side pays the first disk read
    t_read, t_class, t_tables = [], [], []
    scenarios, env = load_scenarios(), default_env()
    for _ in range(2):  # best of two: a shared, noisy machine
        t0 = time.perf_counter()
        log = read_logs([root])
        t_read.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        frame = classify_frame(log.decisions, scenarios, env)
        t_class.append(time.perf_counter() - t0)
        a = Analysis(tuple(log.files), frame, log.startups, scenarios, env)
        t0 = time.perf_counter()
        res = compute(a)
        t_tables.append(time.perf_counter() - t0)
    r, cl, tb = min(t_read), min(t_class), min(t_tables)
    n = log.decisions.height
    missing = ", ".join(sorted(res.missing)) or "none"
    print(f"corpus: {n} decisions in {len(log.files)} files; tables not computable: {missing}")
    print(f"baseline read_logs     : {r:6.2f} s  {n / r:10,.0f} decisions/s")
    print(f"classify (scenarios)   : {cl:6.2f} s  {n / cl:10,.0f} decisions/s")
    print(f"every table and test   : {tb:6.2f} s")
    print(f"stats cost / read cost : {(cl + tb) / r:.3f}x (what stats adds on top of reading)")
    sweep_root = _corpus("sweep_10k", N_SWEEP)
    a = analyse([sweep_root])
    settings = len(THRESHOLDS) + 1 + len(FREQUENCIES) * len(CONSISTENCIES)
    t0 = time.perf_counter()
    s = sensitivity(a, DIGESTS)
    t_sweep = time.perf_counter() - t0
    k = s.baseline.n * settings
    print(
        f"sensitivity: {settings} settings x {s.baseline.n} decisions = {k:,} re-resolutions "
        f"in {t_sweep:.2f} s ({k / t_sweep:,.0f}/s; {len(s.skipped)} skipped)"
    )
