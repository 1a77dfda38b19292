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
    """`python -m bench [name ...]`."""
    wanted = set(sys.argv[1:])
    names = sorted(
        m.name for m in pkgutil.iter_modules(bench.__path__) if m.name.startswith("bench_")
    )
    for name in names:
        if wanted and name not in wanted and name.removeprefix("bench_") not in wanted:
            continue
        print(f"\n=== {name} ===", flush=True)
        t0 = time.perf_counter()
        importlib.import_module(f"bench.{name}").main([])
        print(f"--- {name}: {time.perf_counter() - t0:.1f} s wall", flush=True)
    if table.ROWS:
        print(f"\n=== summary (scale {table.scale()}, {table.rounds()} rounds) ===")
        print(table.render(), flush=True)


if __name__ == "__main__":
    main()
