"""The resolver on a fleet-sized map: load + index time and per-call time, flat in map size.

`python -m bench map`. A synthetic corridor grid (bench/synth_map.py) of SASCTL_BENCH_MAP_NODES
nodes (default 100,000: 30,000 POIs, 20,000 of them plants) is generated once under
bench/_data/. Measured, SASCTL_BENCH_ROUNDS rounds each (median, min-max):

- load + index: `load_env` on the three files, `Resolver(env)` and its first answer to "take
  me to the closest plant" (the indexes that instruction reads: obj_ids, classes, the
  plants' Step 6 grid; node names and attribute values only by their first words, which it
  does not hold; see labels.PhraseIndex.lazy), cold (the map cache off: what the first run
  on a map pays, less writing the cache), cold with every index built (`Labels.complete`:
  the most the first instructions of a run can add) and warm (the cache written by a first
  run: every later run on the same files), against `load_env` + the prepared linear scan's
  `prepare` + its first answer, and beside the floor: reading and orjson-parsing the two
  GeoJSON files alone (no checks, no objects kept);
- per call, distinct spellings (every text cache misses) and, for Step 6, a different pose on
  each call: compiled against the prepared scan (bench/baseline_resolver.py).
"""

from __future__ import annotations

import gc
import itertools
import os
import random
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import orjson

from bench import baseline_resolver, table
from bench.bench_resolve import over_rounds, rounds_of, spellings
from bench.synth_map import write_map
from sasctl import cache
from sasctl.env import Pose, load_env
from sasctl.env.load import gc_paused
from sasctl.resolve.resolver import Resolver

DATA = Path(__file__).resolve().parent / "_data"
CASES = (
    ("step 1 id", "go to node 777"),
    ("step 2 name", "go to room_5003"),
    ("step 3 obj_id", "go to plant_54321"),
    ("step 6 nearest", "take me to the closest plant"),
    ("miss", "go to the kitchen sink"),
)


def _map(n: int) -> Path:
    d = DATA / f"map_{n}"
    marker = d / ".complete"
    if not marker.exists():
        t0 = time.perf_counter()
        write_map(d, n)
        marker.touch()
        print(f"generated a {n:,}-node map in {time.perf_counter() - t0:.1f} s")
    return d


def _parse_floor(d: Path) -> float:
    """Seconds to read and orjson-parse the two GeoJSON files and free the documents, with
    the collector paused (as the loader runs): what no loader that checks every value can
    undercut, whatever it does with the values."""
    gc.collect()
    t0 = time.perf_counter()
    with gc_paused():
        for name in ("route_graph.geojson", "semantic_objects_static.geojson"):
            doc = orjson.loads((d / name).read_bytes())
            del doc
    return time.perf_counter() - t0


@contextmanager
def cache_off() -> Iterator[None]:
    """The map cache disabled (`SASCTL_CACHE=0`) for the block."""
    os.environ[cache.OFF_VAR] = "0"
    try:
        yield
    finally:
        del os.environ[cache.OFF_VAR]


@contextmanager
def own_cache(home: str) -> Iterator[None]:
    """XDG_CACHE_HOME at `home` for the block (the bench's own map cache, emptied each round;
    the user's, and the semantic bench's model cache, are left alone)."""
    was = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = home
    try:
        yield
    finally:
        if was is None:
            del os.environ["XDG_CACHE_HOME"]
        else:
            os.environ["XDG_CACHE_HOME"] = was


# What the load + index rows time after `Resolver(env)`: the first answer to Step 6's case, so
# that the indexes built where a step first needs them (Step 6's grid of the class asked for,
# the name-span index for a text short enough to be inside a name) are paid for when that
# step needs them, as a user's first instruction pays.
FIRST = "take me to the closest plant"


def _load_and_index(d: Path, every: bool = False) -> tuple[Resolver, float, float]:
    """`load_env` + `Resolver` + the first "closest plant" (with `every`, then every index built
    on first use built too), and the wall and CPU seconds they took (a full collection first,
    outside). On the shared machine the wall time also holds the waits for a core."""
    gc.collect()
    t0, c0 = time.perf_counter(), time.process_time()
    res = Resolver(load_env(d))
    res.resolve(FIRST, Pose(0.0, 0.0))
    if every:
        res.labels.complete()
    return res, time.perf_counter() - t0, time.process_time() - c0


def main(argv: list[str]) -> None:
    """Print and record load + index and per-call rows."""
    n = int(os.environ.get("SASCTL_BENCH_MAP_NODES", "100000"))
    d = _map(n)
    rounds = table.rounds()
    cold: list[float] = []
    cold_cpu: list[float] = []
    every: list[float] = []
    warm: list[float] = []
    first: list[float] = []
    base: list[float] = []
    floor: list[float] = []
    with tempfile.TemporaryDirectory(prefix="sasctl-bench-cache-") as home, own_cache(home):
        for _ in range(rounds):
            shutil.rmtree(Path(home) / "sasctl", ignore_errors=True)
            with cache_off():
                _, seconds, cpu = _load_and_index(d)
                cold.append(seconds)
                cold_cpu.append(cpu)
                every.append(_load_and_index(d, every=True)[1])
                t0 = time.perf_counter()
                prep = baseline_resolver.prepare(load_env(d), ())
                baseline_resolver.resolve_prepared(prep, FIRST, Pose(0.0, 0.0))
                base.append(time.perf_counter() - t0)
            first.append(_load_and_index(d)[1])  # writes the cache
            res, seconds, _ = _load_and_index(d)
            warm.append(seconds)
            floor.append(_parse_floor(d))
    env = res.env
    print(f"{n:,} nodes, {len(env.pois):,} POIs, {len(env.edges):,} edges")
    once = table.cell(table.Stat.of(first), "s")
    print(f"  first run on a map (cold + writing the cache): {once}")
    print(f"  cold, CPU time of this process: {table.cell(table.Stat.of(cold_cpu), 's')}")
    parse = table.Stat.of(floor)
    rows = [
        table.record(
            table.Row(
                f"map load + index, {n:,} nodes, {case}",
                "s",
                table.Stat.of(times),
                {**against, "parse only": parse},
                note="target <= 1 s",
            )
        )
        for case, times, against in (
            ("cold", cold, {"load + prepare scan": table.Stat.of(base)}),
            ("cold, every index", every, {"cold": table.Stat.of(cold)}),
            ("warm (cached)", warm, {"cold": table.Stat.of(cold)}),
        )
    ]
    side = max(p.x for p in env.pois)
    rng = random.Random(5)
    for name, text in CASES:
        poses = [Pose(rng.uniform(0, side), rng.uniform(0, side)) for _ in range(10_000)]
        it = itertools.cycle(poses)
        texts = spellings(text, 2_000)
        r = res.resolve(text, poses[0])
        b = baseline_resolver.resolve_prepared(prep, text, poses[0])
        assert (r.node_id, r.step) == (b.node_id, b.step), (name, r, b)
        over_rounds(rounds, lambda t, i=it, rs=res: rs.resolve(t, next(i)), texts)
        compiled = rounds_of()
        over_rounds(
            rounds,
            lambda t, i=it, p=prep: baseline_resolver.resolve_prepared(p, t, next(i)),
            texts[:20],
        )
        answer = f"node {r.node_id}" if r.node_id is not None else r.reason[:30]
        rows.append(
            table.record(
                table.Row(
                    f"resolve {name} ({answer}), {n:,} nodes",
                    "µs",
                    compiled,
                    {"prepared scan": rounds_of()},
                    note="target <= 50 µs",
                )
            )
        )
    print(table.render(rows))
