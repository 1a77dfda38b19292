"""`make fuzz`: random mutation of logs, maps, policies, digests, VLM replies and instructions.

For FUZZ_SECONDS (default 60) each round picks a target, mutates a real seed input (the
dataset's logs and digest, the FIIR map and policy, real VLM replies) and feeds it to the code
that reads it, in process. A finding is any exception other than the documented one-line error
(`SasctlError`), a case that takes longer than HANG_S, or a broken invariant (a record the
writer could not write, a reader node id that differs from what the validator accepted, an L3a
answer naming a node the map lacks or a negated instruction that resolved). Findings are saved
under FUZZ_OUT (default bench/_data/fuzz/) with their input; the summary prints cases per second.

Not part of `make test` (it runs for a set time and competes for the CPU).
"""

from __future__ import annotations

import json
import os
import random
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sasctl.audit import read_logs
from sasctl.audit.loggable import loggable
from sasctl.audit.validate import validate_file
from sasctl.digest.load import load_digest
from sasctl.env import default_env
from sasctl.env.load import load_graph, load_pois, load_policy
from sasctl.errors import SasctlError
from sasctl.fileio import dumps_canonical
from sasctl.resolve.resolver import Resolver
from sasctl.vlm.parse import parse_confirmation, parse_decision

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "fixtures" / "dataset" / "data"
FIIR = ROOT / "sasctl" / "env" / "data" / "fiir"
HANG_S = 5.0

HOSTILE_VALUES: list[Any] = [
    None, True, -1, 0, 2**31, 2**63, 10**30, -(10**30), 5.0, 1e308, -1e-308, "", "x" * 1000,
    "\x1b[2J", "\ud800", "../../x", [], {}, [[[[[]]]]], {"a": {"b": {"c": None}}}, "NaN",
]  # fmt: skip
HOSTILE_TEXT = [
    "{", "}", "[", "]", '"', "\\", ",", ":", "NaN", "Infinity", "-", "1e999", "\x00", "\xff",
    "&a ", "*a", "!!python/object ", "\n", "\t", "  ", "node -", "n't ", "don't ", "\u202e",
    "<think>", "</think>", "```", "0" * 50,
]  # fmt: skip


class Hang(Exception):
    """A case ran past HANG_S."""


def _alarm(signum: int, frame: Any) -> None:
    raise Hang


# ---- mutation --------------------------------------------------------------------------------


def mutate_text(rng: random.Random, text: str) -> str:
    """A few random edits: delete, duplicate, insert hostile tokens, flip characters."""
    s = text
    for _ in range(rng.randint(1, 4)):
        if not s:
            s = rng.choice(HOSTILE_TEXT)
            continue
        i = rng.randrange(len(s))
        op = rng.random()
        if op < 0.25:
            s = s[:i] + s[i + rng.randint(1, 20) :]
        elif op < 0.5:
            s = s[:i] + rng.choice(HOSTILE_TEXT) * rng.choice((1, 1, 3, 1000)) + s[i:]
        elif op < 0.75:
            j = min(len(s), i + rng.randint(1, 200))
            s = s[:j] + s[i:j] + s[j:]
        else:
            s = s[:i] + chr(rng.randrange(0, 0x3000)) + s[i + 1 :]
    return s


def mutate_obj(rng: random.Random, obj: Any, depth: int = 0) -> Any:
    """Replace a random value somewhere in a JSON structure with a hostile one."""
    if isinstance(obj, dict) and obj and depth < 8:
        k = rng.choice(list(obj))
        out = dict(obj)
        r = rng.random()
        if r < 0.1:
            out.pop(k)
        elif r < 0.5:
            out[k] = rng.choice(HOSTILE_VALUES)
        else:
            out[k] = mutate_obj(rng, obj[k], depth + 1)
        return out
    if isinstance(obj, list) and obj and depth < 8:
        i = rng.randrange(len(obj))
        out_l = list(obj)
        out_l[i] = (
            mutate_obj(rng, obj[i], depth + 1) if rng.random() < 0.6 else rng.choice(HOSTILE_VALUES)
        )
        return out_l
    return rng.choice(HOSTILE_VALUES)


def dumps(obj: Any) -> str:
    return json.dumps(obj, allow_nan=True)


# ---- targets ---------------------------------------------------------------------------------


class Seeds:
    def __init__(self) -> None:
        logs = sorted(DATA.glob("session_*/**/*.jsonl"))
        self.logs = [p.read_text() for p in logs if "M" not in p.name[:2]][:60]
        self.graph = json.loads((FIIR / "route_graph.geojson").read_text())
        self.pois = json.loads((FIIR / "semantic_objects_static.geojson").read_text())
        self.policy = (FIIR / "policy.yaml").read_text()
        self.digest = json.loads((DATA / "memory" / "memory_digest_97241265.json").read_text())
        self.replies = [
            p.read_text() for p in sorted(DATA.glob("session_*/**/vlm_*_response.txt"))
        ][:200] or ['{"node_id": 9, "reason": "r"}']
        self.instructions = sorted(
            {
                json.loads(x).get("instruction", "")
                for t in self.logs
                for x in t.splitlines()
                if '"instruction"' in x
            }
        )
        self.env = default_env()
        self.resolver = Resolver.from_digest(
            self.env, load_digest(DATA / "memory" / "memory_digest_97241265.json")
        )


def t_log(rng: random.Random, s: Seeds, tmp: Path) -> str:
    lines = rng.choice(s.logs).splitlines()
    i = rng.randrange(len(lines))
    if rng.random() < 0.5:
        try:
            lines[i] = dumps(mutate_obj(rng, json.loads(lines[i])))
        except ValueError:
            lines[i] = mutate_text(rng, lines[i])
    else:
        lines[i] = mutate_text(rng, lines[i])
    blob = "\n".join(lines) + ("\n" if rng.random() < 0.9 else "")
    path = tmp / "audit.jsonl"
    path.write_text(blob, encoding="utf-8", errors="surrogatepass")
    report = validate_file(path)
    frame = read_logs([path]).decisions
    bad = {e.line for e in report.errors}
    raw = blob.split("\n")
    for line, node in frame.select("line", "node_id").iter_rows():
        if line in bad:
            continue
        value = json.loads(raw[line - 1]).get("node_id")
        integral = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
        if integral and not isinstance(value, bool) and node != int(value):
            raise AssertionError(f"validated node_id {value!r} read as {node!r}")
    return blob


def t_map(rng: random.Random, s: Seeds, tmp: Path) -> str:
    g, p = s.graph, s.pois
    if rng.random() < 0.5:
        g = mutate_obj(rng, g)
    else:
        p = mutate_obj(rng, p)
    gt, pt = dumps(g), dumps(p)
    if rng.random() < 0.3:
        gt = mutate_text(rng, gt)
    (tmp / "g.geojson").write_text(gt, errors="surrogatepass")
    (tmp / "p.geojson").write_text(pt, errors="surrogatepass")
    try:
        nodes, _, _ = load_graph(tmp / "g.geojson")
        load_pois(tmp / "p.geojson", nodes)
    except SasctlError as err:
        _one_line(err)
    return gt[:2000] + "\n----\n" + pt[:2000]


def t_policy(rng: random.Random, s: Seeds, tmp: Path) -> str:
    text = mutate_text(rng, s.policy)
    (tmp / "policy.yaml").write_text(text, errors="surrogatepass")
    try:
        load_policy(tmp / "policy.yaml")
    except SasctlError as err:
        _one_line(err)
    return text


def t_digest(rng: random.Random, s: Seeds, tmp: Path) -> str:
    text = dumps(mutate_obj(rng, s.digest))
    if rng.random() < 0.3:
        text = mutate_text(rng, text)
    (tmp / "d.json").write_text(text, errors="surrogatepass")
    d = load_digest(tmp / "d.json")
    r = Resolver.from_digest(s.env, d)
    for instr in rng.sample(s.instructions, min(3, len(s.instructions))):
        _check_resolution(r, instr, s)
    return text


def t_reply(rng: random.Random, s: Seeds, tmp: Path) -> str:
    text = mutate_text(rng, rng.choice(s.replies))
    d = parse_decision(text)
    if d.node_id is not None and not 0 <= d.node_id <= 2**31 - 1:
        raise AssertionError(f"parsed node id {d.node_id}")
    parse_confirmation(text)
    return text


def t_instruction(rng: random.Random, s: Seeds, tmp: Path) -> str:
    text = mutate_text(rng, rng.choice(s.instructions))
    _check_resolution(s.resolver, text, s)
    return text


def t_record(rng: random.Random, s: Seeds, tmp: Path) -> str:
    line = rng.choice(rng.choice(s.logs).splitlines())
    rec = mutate_obj(rng, json.loads(line))
    clean, _ = loggable(rec)
    dumps_canonical(clean)  # must never raise: the writer's guarantee
    return dumps(rec)[:4000]


def _check_resolution(r: Resolver, text: str, s: Seeds) -> None:
    res = r.resolve(text)
    if not res.escalated:
        if res.node_id not in s.env.nodes:
            raise AssertionError(f"resolved to missing node {res.node_id}")
        if res.negation_markers:
            raise AssertionError("a negated instruction resolved")


def _one_line(err: SasctlError) -> None:
    if "\n" in str(err):
        raise AssertionError(f"multi-line error: {str(err)[:300]!r}")


TARGETS: dict[str, Callable[[random.Random, Seeds, Path], str]] = {
    "logs": t_log,
    "maps": t_map,
    "policies": t_policy,
    "digests": t_digest,
    "vlm_replies": t_reply,
    "instructions": t_instruction,
    "records": t_record,
}


def main() -> int:
    seconds = float(os.environ.get("FUZZ_SECONDS", "60"))
    seed = int(os.environ.get("FUZZ_SEED", str(int(time.time()))))
    out = Path(os.environ.get("FUZZ_OUT", ROOT / "bench" / "_data" / "fuzz"))
    rng = random.Random(seed)
    seeds = Seeds()
    cases: Counter[str] = Counter()
    findings: list[tuple[str, str]] = []
    slowest: dict[str, float] = {}
    signal.signal(signal.SIGALRM, _alarm)
    t_end = time.monotonic() + seconds
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmpd:
        tmp = Path(tmpd)
        while time.monotonic() < t_end:
            name = rng.choice(list(TARGETS))
            c0 = time.monotonic()
            signal.setitimer(signal.ITIMER_REAL, HANG_S)
            try:
                TARGETS[name](rng, seeds, tmp)
            except Hang:
                findings.append((name, f"hang: over {HANG_S:g} s"))
            except Exception as exc:  # a finding: anything but the documented errors
                findings.append((name, "".join(traceback.format_exception(exc))[-3000:]))
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
            slowest[name] = max(slowest.get(name, 0.0), time.monotonic() - c0)
            cases[name] += 1
    elapsed = time.monotonic() - t0
    total = sum(cases.values())
    print(f"fuzz: seed {seed}, {elapsed:.0f} s, {total} cases, {total / elapsed:.0f} cases/s")
    for name in TARGETS:
        print(
            f"  {name:13s} {cases[name]:8d} cases  slowest {slowest.get(name, 0.0) * 1000:8.1f} ms"
        )
    if findings:
        out.mkdir(parents=True, exist_ok=True)
        kinds = Counter((n, f.strip().splitlines()[-1][:160]) for n, f in findings)
        print(f"{len(findings)} findings ({len(kinds)} distinct):")
        for (n, last), k in kinds.most_common():
            print(f"  {k:5d} {n}: {last}")
        (out / f"findings_{seed}.txt").write_text(
            "\n\n".join(f"== {n}\n{f}" for n, f in findings[:200])
        )
        print(f"details: {out}/findings_{seed}.txt")
        return 1
    print("0 findings: 0 tracebacks, 0 hangs, 0 broken invariants")
    return 0


if __name__ == "__main__":
    sys.exit(main())
