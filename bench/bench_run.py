"""`sasctl run` throughput: 10,000 instructions through the whole loop on the sim (issue 6).

The loop is the real one (`Navigator.run_all`): resolve (L3a with the session B-C digest),
validate, simulated navigation (simulated time), confirmation, and one fsynced append per
record. The instruction mix is a scripted mission covering Steps 0, 1, 2, 6, a negation, an
escalation and a blocked goal. Baselines in the same run:
  * the same loop with fsync off (what durability costs),
  * write-only: the same number of decision records appended with fsync and nothing else
    (the floor the disk sets for one-record-per-decision durability).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from sasctl.audit.writer import AuditWriter
from sasctl.digest import load_digest
from sasctl.env import default_env
from sasctl.navigate.backends.sim import SimRobot, profile_for
from sasctl.navigate.clock import SimClock
from sasctl.navigate.navigator import STAGES, Navigator
from sasctl.navigate.provenance import provenance
from sasctl.navigate.records import RunInfo
from sasctl.navigate.resolver import Resolver

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "bench" / "_data" / "run"
DIGEST = ROOT / "fixtures" / "dataset" / "data" / "memory" / "memory_digest_97241265.json"
N = 10_000
MISSION = [
    "go to cb204",
    "Take me to the closest plant",
    "go to a place to take a short break for personal needs",
    "It is too hot in here, take me somewhere I can get some fresh air",
    "go to node 7",
    "go to lab_cb204",
    "don't take me to the restroom",
    "Take me somewhere pretty",
    "go to node 99",
    "go to toilet m",
]


def _navigator(logs: Path, durable: bool) -> Navigator:
    env = default_env()
    digest = load_digest(DIGEST)
    clock = SimClock()
    robot = SimRobot(env, seed=1, profile=profile_for("xplorer-b"), clock=clock)
    writer = AuditWriter.create(logs, "xplorer-b", clock.now())
    writer.durable = durable
    run = RunInfo("xplorer-b", "sim", provenance())
    return Navigator(env, Resolver.from_digest(env, digest), robot, writer, run, digest, clock)


def _loop(logs: Path, durable: bool) -> tuple[float, Navigator]:
    nav = _navigator(logs, durable)
    instructions = [MISSION[i % len(MISSION)] for i in range(N)]
    nav.start()
    t0 = time.perf_counter()
    nav.run_all(instructions)
    return time.perf_counter() - t0, nav


def _write_only(logs: Path, nav: Navigator) -> float:
    """Append the records the loop produced, fsync each: nothing but the disk."""
    from sasctl.navigate.records import decision_record

    recs = [decision_record(d) for d in nav.decisions]
    writer = AuditWriter.create(logs, "write-only", time.time())
    t0 = time.perf_counter()
    for r in recs:
        writer.append(r)
    dt = time.perf_counter() - t0
    writer.close()
    return dt


def main(argv: list[str]) -> None:
    """Print decisions/s through the loop, the share per stage, and the baselines' ratios."""
    shutil.rmtree(DATA, ignore_errors=True)
    dt, nav = _loop(DATA / "durable", durable=True)
    assert len(nav.decisions) == N
    dt_nosync, _ = _loop(DATA / "no_fsync", durable=False)
    dt_write = _write_only(DATA / "write_only", nav)
    rate = N / dt
    size = nav.writer.path.stat().st_size
    print(f"{N} instructions, sim backend, digest 97241265, log {size / 1e6:.1f} MB")
    print(f"whole loop (fsync per record) : {dt:6.2f} s  {rate:9,.0f} decisions/s")
    print(f"same loop without fsync       : {dt_nosync:6.2f} s  {N / dt_nosync:9,.0f} decisions/s")
    print(f"write-only, fsync per record  : {dt_write:6.2f} s  {N / dt_write:9,.0f} records/s")
    print(f"ratio loop / no-fsync loop    : {dt / dt_nosync:5.2f}x (the cost of durability)")
    print(f"ratio loop / write-only       : {dt / dt_write:5.2f}x (1.0 = the disk is the limit)")
    total = sum(nav.times.seconds.values())
    print("share of loop time per stage (fsync loop):")
    for stage in STAGES:
        s = nav.times.seconds[stage]
        print(f"  {stage:9s} {s:7.3f} s  {100 * s / total:5.1f} %  {1e6 * s / N:8.1f} µs/decision")
    other = dt - total
    print(f"  {'other':9s} {other:7.3f} s  {100 * other / dt:5.1f} % of wall (record building)")
