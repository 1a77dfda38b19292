"""Extract 1,000,000 synthetic decision records end to end: wall time, peak RSS, ratio.

`python -m bench extract [--n N] [--files F]`. Both contenders run in a fresh subprocess on the
same files (bench/_data/, generated once by bench/synth.py and reused): `sasctl extract` (read
the logs, M1..M5, write JSONL) and the pure-Python baseline (bench/baseline_extract.py, same
outputs, json.loads per line). Targets on the 2-core reference machine: <= 30 s, <= 4 GB peak
RSS, >= 10x the baseline.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

from bench.synth import write_synthetic_logs

DATA = Path(__file__).resolve().parent / "_data"
ROOT = DATA.parent.parent
TARGET_S, TARGET_RSS_MB, TARGET_RATIO = 30.0, 4096.0, 10.0
PLATFORMS = ("xplorer-b", "xplorer-c")


def dataset(n: int, files: int, seed: int = 0) -> Path:
    """The synthetic logs for this size, generated once."""
    d = DATA / f"extract_{n}_{files}_{seed}"
    stamp = d / "MANIFEST.json"
    want = {"n": n, "files": files, "seed": seed}
    if stamp.is_file() and json.loads(stamp.read_text()) == want:
        return d
    shutil.rmtree(d, ignore_errors=True)
    t0 = time.perf_counter()
    paths = write_synthetic_logs(d, n, seed=seed, files=files)
    size = sum(p.stat().st_size for p in paths)
    print(
        f"generated {n} decisions in {files} files, {size / 1e9:.2f} GB, "
        f"{time.perf_counter() - t0:.1f} s",
        flush=True,
    )
    stamp.write_text(json.dumps(want))
    return d


def child(which: str, logs: str, out: str) -> None:
    """Run one contender in this process and print its wall time and peak RSS as JSON."""
    t0 = time.perf_counter()
    if which == "ours":
        from sasctl.env import default_env
        from sasctl.extract import ExtractOptions, run_extract

        env = default_env()
        opts = ExtractOptions(env.policy.promotion, PLATFORMS)
        r = run_extract([logs], Path(out), env, opts)
        n = r.decisions
    else:
        from bench.baseline_extract import extract_baseline, write_baseline
        from sasctl.env import default_env

        mem = extract_baseline([logs], default_env())
        write_baseline(mem, Path(out))
        n = len(mem["M5_task_history"])
    wall = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"which": which, "decisions": n, "wall_s": wall, "rss_mb": rss}))


def _run(which: str, logs: Path) -> dict[str, float]:
    out = DATA / f"out_{which}"
    shutil.rmtree(out, ignore_errors=True)
    code = f"from bench.bench_extract import child; child({which!r}, {str(logs)!r}, {str(out)!r})"
    t0 = time.perf_counter()
    p = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    result: dict[str, float] = json.loads(p.stdout.strip().splitlines()[-1])
    result["process_s"] = time.perf_counter() - t0  # with interpreter start and imports
    return result


def main(argv: list[str]) -> None:
    """Measure both contenders and print the table and the ratio."""
    ap = argparse.ArgumentParser(prog="bench_extract")
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--files", type=int, default=200)
    ap.add_argument("--skip-baseline", action="store_true")
    a = ap.parse_args(argv)
    logs = dataset(a.n, a.files)
    ours = _run("ours", logs)
    rows = [ours]
    if not a.skip_baseline:
        rows.append(_run("baseline", logs))
    print(
        f"{'contender':10} {'decisions':>10} {'wall s':>8} {'process s':>9} {'peak RSS MB':>11} "
        f"{'records/s':>10}"
    )
    for r in rows:
        print(
            f"{r['which']:10} {int(r['decisions']):>10} {r['wall_s']:>8.1f} "
            f"{r['process_s']:>9.1f} {r['rss_mb']:>11.0f} {r['decisions'] / r['wall_s']:>10.0f}"
        )
    verdict = [
        f"wall {ours['process_s']:.1f} s {'<=' if ours['process_s'] <= TARGET_S else '>'} "
        f"{TARGET_S:.0f} s",
        f"peak RSS {ours['rss_mb']:.0f} MB {'<=' if ours['rss_mb'] <= TARGET_RSS_MB else '>'} "
        f"{TARGET_RSS_MB:.0f} MB",
    ]
    if not a.skip_baseline:
        ratio = rows[1]["process_s"] / ours["process_s"]
        verdict.append(
            f"ratio {ratio:.1f}x the baseline {'>=' if ratio >= TARGET_RATIO else '<'} "
            f"{TARGET_RATIO:.0f}x"
        )
    print("extract: " + "; ".join(verdict), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
