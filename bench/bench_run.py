"""`sasctl run` throughput: 10,000 instructions through the whole loop on the sim (issue 6).

The loop is the real one (`Navigator.decide`): resolve (L3a with the session B-C digest),
validate, simulated navigation (simulated time), confirmation, and one fsynced append per
record. The instruction mix is a scripted mission covering Steps 0, 1, 2, 6, a negation, an
escalation and a blocked goal. Baselines in the same run:
  * the same loop with fsync off (what durability costs),
  * write-only: the loop's own decision records appended with fsync and nothing else
    (the floor the disk sets for one-record-per-decision durability).
fsync latency on a shared disk drifts by several times within a minute, so the three are
interleaved in chunks of 500 decisions and each total is the sum over the same time windows.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from sasctl.audit.record import decision_record
from sasctl.audit.writer import AuditWriter
from sasctl.digest.load import load_digest
from sasctl.env import default_env
from sasctl.navigate.backends.sim import SimRobot, profile_for
from sasctl.navigate.clock import SimClock
from sasctl.navigate.navigator import STAGES, Navigator
from sasctl.navigate.provenance import provenance
from sasctl.navigate.records import RunInfo
from sasctl.resolve.resolver import Resolver

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "bench" / "_data" / "run"
DIGEST = ROOT / "fixtures" / "dataset" / "data" / "memory" / "memory_digest_97241265.json"
N = 10_000
CHUNK = 500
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
    nav = Navigator(env, Resolver.from_digest(env, digest), robot, writer, run, digest, clock)
    nav.start()
    return nav


def _timed_chunk(nav: Navigator, instructions: list[str]) -> float:
    t0 = time.perf_counter()
    for text in instructions:
        nav.decide(text)
    return time.perf_counter() - t0


def main(argv: list[str]) -> None:
    """Print decisions/s through the loop, the share per stage, and the baselines' ratios."""
    shutil.rmtree(DATA, ignore_errors=True)
    durable = _navigator(DATA / "durable", durable=True)
    nosync = _navigator(DATA / "no_fsync", durable=False)
    floor = AuditWriter.create(DATA / "write_only", "write-only", time.time())
    instructions = [MISSION[i % len(MISSION)] for i in range(N)]
    dt = dt_nosync = dt_write = 0.0
    for start in range(0, N, CHUNK):
        chunk = instructions[start : start + CHUNK]
        dt += _timed_chunk(durable, chunk)
        dt_nosync += _timed_chunk(nosync, chunk)
        recs = [decision_record(d) for d in durable.decisions[start : start + CHUNK]]
        t0 = time.perf_counter()
        for r in recs:
            floor.append(r)
        dt_write += time.perf_counter() - t0
    for nav in (durable, nosync):
        nav.shutdown("end_of_input")
    floor.close()
    assert len(durable.decisions) == N
    size = durable.writer.path.stat().st_size
    print(f"{N} instructions, sim backend, digest 97241265, log {size / 1e6:.1f} MB")
    print(f"whole loop (fsync per record) : {dt:6.2f} s  {N / dt:9,.0f} decisions/s")
    print(f"same loop without fsync       : {dt_nosync:6.2f} s  {N / dt_nosync:9,.0f} decisions/s")
    print(f"write-only, fsync per record  : {dt_write:6.2f} s  {N / dt_write:9,.0f} records/s")
    print(f"ratio loop / no-fsync loop    : {dt / dt_nosync:5.2f}x (the cost of durability)")
    print(f"ratio loop / write-only       : {dt / dt_write:5.2f}x (1.0 = the disk is the limit)")
    print("share of loop time per stage (fsync loop | no-fsync loop), µs per decision:")
    for label, nav, total in (("fsync", durable, dt), ("no-fsync", nosync, dt_nosync)):
        parts = ", ".join(
            f"{stage} {100 * nav.times.seconds[stage] / total:.1f}% "
            f"({1e6 * nav.times.seconds[stage] / N:.1f})"
            for stage in STAGES
            if stage != "escalate"  # --vlm none: escalations are logged, never sent
        )
        other = total - sum(nav.times.seconds.values())
        print(f"  {label:8s}: {parts}, other {100 * other / total:.1f}% ({1e6 * other / N:.1f})")
