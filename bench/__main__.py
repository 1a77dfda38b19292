"""Run every benchmark module (`bench/bench_*.py`), or those named on the command line.

Each module exposes `main(argv: list[str]) -> None`, measures against its own baseline in the
same run and prints the ratio. Benchmarks write scratch data under `bench/_data/` (git-ignored).
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import time

import bench
from bench import table


def main() -> None:
    """`python -m bench [name ...] [--option ...]`: options go to the benchmark named."""
    args = sys.argv[1:]
    wanted = {a for a in args if not a.startswith("-")}
    options = [a for a in args if a.startswith("-")]
    names = sorted(
        m.name for m in pkgutil.iter_modules(bench.__path__) if m.name.startswith("bench_")
    )
    names = [n for n in names if not wanted or n in wanted or n.removeprefix("bench_") in wanted]
    if options and len(names) != 1:  # each module has its own options: name the one they are for
        sys.exit(f"bench: options {' '.join(options)} need exactly one benchmark named")
    for name in names:
        print(f"\n=== {name} ===", flush=True)
        t0 = time.perf_counter()
        importlib.import_module(f"bench.{name}").main(options)
        print(f"--- {name}: {time.perf_counter() - t0:.1f} s wall", flush=True)
    if table.ROWS:
        print(f"\n=== summary (scale {table.scale()}, {table.rounds()} rounds) ===")
        print(table.render(), flush=True)


if __name__ == "__main__":
    main()
