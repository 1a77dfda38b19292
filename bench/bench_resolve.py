"""L3a resolve speed: the compiled resolver against the literal Algorithm 1 (issue 3, item 7).

Run: `make bench` or `.venv/bin/python -m bench resolve` (`--quick` for a smoke run).

Per call times come from perf_counter_ns around each call, with the garbage collector paused
as timeit does. Each figure is the median round out of ROUNDS rounds, with its p99; the summary
table gives the median of the rounds' medians with their min-max. Baselines: the literal
transcription (re-normalises every label per call) and the prepared linear scan (labels and
example tokens prepared once: what a competent user writes), both in bench/baseline_resolver.py.
"distinct" calls use 10,000 different spellings of the instruction (random upper/lower case,
runs of spaces and tabs, final punctuation) that all normalise to the same text, so every text
cache misses; "repeated" calls reuse one string, as a robot given the same order does.
"""

from __future__ import annotations

import gc
import itertools
import os
import random
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from bench import baseline_resolver, table
from sasctl.digest.load import PromotionEntry, load_digest
from sasctl.env import Environment, Pose, default_env
from sasctl.resolve.resolver import Resolver

ROOT = Path(__file__).resolve().parents[1]
DIGEST = ROOT / "fixtures" / "dataset" / "data" / "memory" / "memory_digest_97241265.json"
POSE = Pose(2.38, 1.66, 0.0)
CASES = (
    ("M3 hit (step 0)", "go to a place to take a short break for personal needs", None),
    ("step-1 hit", "go to node 7", None),
    ("step-2 hit", "go to cb204", None),
    ("step-6 hit", "Take me to the closest plant", POSE),
    ("escalation", "Take me to the farthest plant", POSE),
)
ROUNDS = 5
HEAVY = ("polars", "scipy", "matplotlib", "jsonschema", "numpy", "pyarrow")


@dataclass(frozen=True, slots=True)
class Timing:
    """Median and 99th percentile of per-call times, in microseconds."""

    calls: int
    median_us: float
    p99_us: float


def timed(fn: Callable[[str], object], texts: Sequence[str]) -> Timing:
    """Time fn over each text once."""
    ns: list[int] = []
    clock = time.perf_counter_ns
    gc.collect()
    gc.disable()
    try:
        for t in texts:
            t0 = clock()
            fn(t)
            ns.append(clock() - t0)
    finally:
        gc.enable()
    ns.sort()
    return Timing(len(ns), statistics.median(ns) / 1000, ns[int(0.99 * (len(ns) - 1))] / 1000)


def over_rounds(rounds: int, fn: Callable[[str], object], texts: Sequence[str]) -> Timing:
    """The median round (by its median per-call time); `rounds_of` keeps all of them."""
    ts = sorted((timed(fn, texts) for _ in range(rounds)), key=lambda t: t.median_us)
    _LAST[:] = [t.median_us for t in ts]
    return ts[len(ts) // 2]


_LAST: list[float] = []  # the per-round medians of the latest `over_rounds`


def rounds_of() -> table.Stat:
    """Median and min-max over the rounds of the latest `over_rounds` call."""
    return table.Stat.of(_LAST)


def spellings(text: str, n: int, seed: int = 7) -> list[str]:
    """n distinct spellings of text (case, spacing, final punctuation): one normalised form."""
    rng = random.Random(seed)
    seen: set[str] = set()
    out: list[str] = []
    words = text.split()
    while len(out) < n:
        flipped = [
            "".join(c.upper() if rng.random() < 0.5 else c.lower() for c in w) for w in words
        ]
        gaps = ["".join(rng.choice(" \t") for _ in range(rng.randint(1, 4))) for _ in words]
        s = "".join(w + g for w, g in zip(flipped, gaps, strict=True)).rstrip()
        s += rng.choice(("", "!", ".", " !!", "?", " ."))
        if s not in seen:
            seen.add(s)
            out.append(s)
    return out


def synthetic(n: int, seed: int = 11) -> list[PromotionEntry]:
    """n promotions shaped like operator phrases: Zipf-distributed words over a 20k vocabulary,
    with a few real corridor words mixed in so common tokens collide across examples."""
    rng = random.Random(seed)
    vocab = [f"w{i:05d}" for i in range(20_000)]
    cum = list(itertools.accumulate(1.0 / (r + 1) for r in range(len(vocab))))
    common = ["take", "me", "to", "the", "somewhere", "room", "door", "near", "go", "place"]
    out = []
    for _ in range(n):
        k = rng.randint(3, 9)
        ws = rng.choices(vocab, cum_weights=cum, k=k) + rng.sample(common, 2)
        rng.shuffle(ws)
        out.append(PromotionEntry((" ".join(ws),), rng.randrange(24), rng.randint(3, 30)))
    return out


def ratio(a: float, b: float) -> str:
    """a / b as text."""
    return f"{a / b:.1f}x" if b else "-"


def bench_cases(
    env: Environment, promos: Sequence[PromotionEntry], calls: int, rounds: int
) -> None:
    """The four kinds of call, compiled (distinct and repeated) against the literal baseline."""
    res = Resolver(env, promos)
    prep = baseline_resolver.prepare(env, promos)
    print(
        f"\nper-call time (median/p99), median of {rounds} rounds of {calls} calls,"
        f" {len(promos)} promotions (session-B digest)"
    )
    head = (
        f"{'case':16} {'answer':28} {'compiled distinct':>18} {'compiled repeated':>18}"
        f" {'prepared scan':>16} {'literal':>16} {'vs prepared':>11}"
    )
    print(head + "\n" + "-" * len(head))
    for name, text, pose in CASES:
        r = res.resolve(text, pose)
        b = baseline_resolver.resolve(env, promos, text, pose)
        assert (r.node_id, r.method, r.step) == (b.node_id, b.method, b.step), name
        texts = spellings(text, calls)
        assert all(res.resolve(t, pose).node_id == r.node_id for t in texts[:200])
        cold = over_rounds(rounds, lambda t, p=pose: res.resolve(t, p), texts)
        cold_rounds = rounds_of()
        hot = over_rounds(rounds, lambda t, p=pose: res.resolve(t, p), [text] * calls)
        pre = over_rounds(
            rounds, lambda t, p=pose: baseline_resolver.resolve_prepared(prep, t, p), texts
        )
        pre_rounds = rounds_of()
        base = over_rounds(
            rounds, lambda t, p=pose: baseline_resolver.resolve(env, promos, t, p), texts
        )
        answer = f"{r.method} {r.node_id} s{r.step}" if r.node_id is not None else r.reason[:28]
        print(
            f"{name:16} {answer:28} {_mp(cold):>18} {_mp(hot):>18} {_mp(pre):>16}"
            f" {_mp(base):>16} {ratio(pre.median_us, cold.median_us):>11}"
        )
        table.record(
            table.Row(
                f"resolve {name}, FIIR map",
                "µs",
                cold_rounds,
                {"prepared scan": pre_rounds, "literal Alg. 1": rounds_of()},
            )
        )


def _mp(t: Timing) -> str:
    return f"{t.median_us:.1f}/{t.p99_us:.1f} µs"


def bench_scaling(
    env: Environment, real: Sequence[PromotionEntry], calls: int, rounds: int
) -> None:
    """Compiled vs the prepared linear scan as the digest grows to 100,000 promotions."""
    print(
        f"\nscaling: median/p99 per call; compiled: median of {rounds} rounds of {calls} distinct"
        " spellings; prepared scan: n calls"
    )
    head = (
        f"{'promotions':>10} {'build s':>8} {'case':16} {'answer':24} {'compiled':>16}"
        f" {'prepared scan':>18} {'speed-up':>9}"
    )
    print(head + "\n" + "-" * len(head))
    medians: dict[tuple[str, int], float] = {}
    for n in (10, 1_000, 100_000):
        promos = list(real) + synthetic(n - len(real))
        t0 = time.perf_counter()
        res = Resolver(env, promos)
        build = time.perf_counter() - t0
        prep = baseline_resolver.prepare(env, promos)
        for name, text, pose in (CASES[0], CASES[-1]):
            r = res.resolve(text, pose)
            texts = spellings(text, calls)
            cold = over_rounds(rounds, lambda t, p=pose, rs=res: rs.resolve(t, p), texts)
            cold_rounds = rounds_of()
            medians[name, n] = cold.median_us
            base_calls = {10: calls, 1_000: max(50, calls // 20), 100_000: 20}[n]
            base = over_rounds(
                rounds,
                lambda t, p=pose, pp=prep: baseline_resolver.resolve_prepared(pp, t, p),
                spellings(text, base_calls),
            )
            answer = f"{r.method} {r.node_id}" if r.node_id is not None else r.reason[:24]
            based = f"{_mp(base)} (n={base.calls})"
            print(
                f"{n:>10} {build:>8.2f} {name:16} {answer:24} {_mp(cold):>16}"
                f" {based:>18} {ratio(base.median_us, cold.median_us):>9}"
            )
            if n == 100_000:
                table.record(
                    table.Row(
                        f"resolve {name}, {n:,} promotions",
                        "µs",
                        cold_rounds,
                        {"prepared scan": rounds_of()},
                    )
                )
    growth = ", ".join(
        f"{name}: {ratio(medians[name, 100_000], medians[name, 10])}"
        for name in (CASES[0][0], CASES[-1][0])
    )
    print(f"  compiled median, 100,000 vs 10 promotions (target <= 2x): {growth}")


def bench_process(runs: int) -> None:
    """Whole-process wall time of `sasctl resolve "go to cb204"` and what it imports.

    The commands are interleaved run by run, so a burst of load on the shared machine hits
    all of them alike."""
    exe = str(Path(sys.executable).with_name("sasctl"))
    # Byte-compile sasctl first, as `pip install` does: with PYTHONDONTWRITEBYTECODE set (as
    # on this machine) an editable checkout would compile every module from source on every
    # run, while typer, installed by pip, loads its bytecode.
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "sasctl")], check=True)
    cmds = {
        "resolve": [exe, "resolve", "go to cb204"],
        # The semantic cascade on an instruction Step 2 answers: the step is never built.
        "semantic": [exe, "resolve", "go to cb204", "--cascade", "semantic"],
        "help": [exe, "--help"],
        "typer": [sys.executable, "-c", "import typer"],
        "pass": [sys.executable, "-c", "pass"],
    }
    ms: dict[str, list[float]] = {k: [] for k in cmds}
    for _ in range(runs):
        for k, cmd in cmds.items():
            t0 = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=True)
            ms[k].append((time.perf_counter() - t0) * 1000)
    st = {k: table.Stat.of(v) for k, v in ms.items()}
    p = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "sasctl", "resolve", "go to cb204"],
        capture_output=True,
        text=True,
        check=True,
    )
    imported = {line.split("|")[-1].strip().split(".")[0] for line in p.stderr.splitlines()}
    heavy = sorted(set(HEAVY) & imported)
    print(f"\nwhole process, {runs} interleaved runs each: median (min-max)")
    print(f'  sasctl resolve "go to cb204"   {table.cell(st["resolve"], "ms")}  (target <= 120 ms)')
    print(f"  ... --cascade semantic         {table.cell(st['semantic'], 'ms')}")
    print(f"  sasctl --help                  {table.cell(st['help'], 'ms')}")
    print(f'  python -c "import typer"       {table.cell(st["typer"], "ms")}')
    print(f"  python -c pass                 {table.cell(st['pass'], 'ms')}")
    print(f"  heavy modules imported on this path: {', '.join(heavy) if heavy else 'none'}")
    row = table.Row(
        'start-up: sasctl resolve "go to cb204"',
        "ms",
        st["resolve"],
        {'python -c "import typer"': st["typer"], "python -c pass": st["pass"]},
        note="target <= 120 ms and ratio >= 0.4 vs import typer",
    )
    table.record(row)
    table.record(
        table.Row(
            'start-up: sasctl resolve "go to cb204" --cascade semantic',
            "ms",
            st["semantic"],
            {"the paper cascade": st["resolve"]},
            note="target: no slower than the paper cascade (the step is not built)",
        )
    )
    print(f"  ratio to import typer: {ratio(st['resolve'].median, st['typer'].median)}"
          " (target <= 2.5x)")  # fmt: skip


def main(argv: list[str]) -> None:
    """`python -m bench resolve [--quick]`."""
    quick = "--quick" in argv or "--quick" in sys.argv
    calls, rounds = (1_000, 1) if quick else (10_000, ROUNDS)
    env = default_env()
    real = load_digest(DIGEST).promotions
    print(f"load average at start: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    bench_cases(env, real, calls, rounds)
    bench_scaling(env, real, calls, rounds)
    bench_process(5 if quick else 15)
    print(f"load average at end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main(sys.argv[1:])
