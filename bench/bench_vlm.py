"""L3b overheads that are sasctl's own, not the model's (issue 7).

1. Prompt building: the §4.3 prompt for the FIIR manifest with a digest, per call.
2. Reply parsing: `parse_decision` over the 16 real replies of the dataset plus malformed
   variants (fences, </think>, prose), against `json.loads` of the clean replies (baseline).
3. One escalation through the real httpx client and the loopback fake Ollama (zero scripted
   inference time), against the same escalation answered in-process by the replay backend
   (baseline): what the HTTP seam costs per L3b call, to compare with the 2.6–8.9 s of §7.1.
4. Queueing: two threads escalating at once against one inference slot of 50 ms; the
   measured `queue_ms` of the waiter against that slot time.
"""

from __future__ import annotations

import json
import statistics
import threading
import time
from collections.abc import Callable
from pathlib import Path

from sasctl.contract import build_manifest, observe
from sasctl.digest.load import load_digest
from sasctl.env import Pose, default_env
from sasctl.navigate.l3b import L3bReasoner
from sasctl.vlm.fake_ollama import FakeOllama
from sasctl.vlm.limiter import LimitedBackend
from sasctl.vlm.ollama import OllamaBackend
from sasctl.vlm.parse import parse_decision
from sasctl.vlm.prompt import decision_prompt
from sasctl.vlm.replay import ReplayBackend
from sasctl.vlm.script import Script
from sasctl.vlm.types import L3bDecision

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "fixtures" / "dataset" / "data"
SIT = "Take me somewhere I can sit and relax"
POSE = Pose(2.29, 1.63, 3.03)


def per_call(fn: Callable[[], object], n: int) -> float:
    """Median seconds per call over five rounds of n calls."""
    rounds = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        rounds.append((time.perf_counter() - t0) / n)
    return statistics.median(rounds)


def replies() -> tuple[list[str], list[str]]:
    """(clean real replies, the same replies as models also send them)."""
    clean = [
        p.read_text(encoding="utf-8")
        for p in sorted(DATA.glob("session_*/mission_folders/*/*/vlm_decision_response.txt"))
    ]
    messy = []
    for r in clean:
        messy += [r, f"```json\n{r}\n```", f"<think>node 15?</think>{r}", f"Answer: {r} Done."]
    return clean, messy


def queueing(slot_s: float) -> float:
    """The waiter's queue_ms when two escalations meet at one inference slot."""
    script = Script.from_items(
        [{"instruction": SIT, "reply": '{"node_id": 9}', "delay_s": slot_s, "hold_until": 2}]
    )
    env = default_env()
    manifest = build_manifest(env)
    out: list[L3bDecision] = []
    with FakeOllama(script, parallel=1) as fake:

        def one() -> None:
            backend = LimitedBackend(OllamaBackend(fake.url, "qwen3.5:4b"), 1)
            out.append(L3bReasoner(backend)(SIT, observe(manifest, POSE), manifest))

        threads = [threading.Thread(target=one) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    return max(d.queue_ms for d in out)


def main(argv: list[str]) -> None:
    """Print per-call costs, each against its baseline, and the ratios."""
    env = default_env()
    manifest = build_manifest(env)
    digest = load_digest(DATA / "memory" / "memory_digest_97241265.json")
    t_prompt = per_call(lambda: decision_prompt(SIT, manifest, POSE, digest), 300)
    chars = len(decision_prompt(SIT, manifest, POSE, digest))
    print(f"prompt build: {t_prompt * 1e6:8.1f} µs per prompt ({chars} chars)")

    clean, messy = replies()
    t_parse = per_call(lambda: [parse_decision(r) for r in messy], 200) / len(messy)
    t_json = per_call(lambda: [json.loads(r) for r in clean], 200) / len(clean)
    print(
        f"reply parse:  {t_parse * 1e6:8.1f} µs per reply ({len(messy)} real + repaired); "
        f"json.loads baseline {t_json * 1e6:.1f} µs; ratio {t_parse / t_json:.1f}x"
    )

    script = Script.from_items([{"instruction": SIT, "reply": clean[0]}])
    obs = observe(manifest, POSE)
    replay = L3bReasoner(ReplayBackend(script))
    t_replay = per_call(lambda: replay(SIT, obs, manifest), 100)
    with FakeOllama(script) as fake:
        http = L3bReasoner(OllamaBackend(fake.url, "qwen3.5:4b"))
        http(SIT, obs, manifest)  # open the keep-alive connection outside the timing
        t_http = per_call(lambda: http(SIT, obs, manifest), 100)
    print(
        f"escalation:   {t_http * 1e3:8.2f} ms per L3b call over HTTP (fake Ollama, 0 s "
        f"inference); replay baseline {t_replay * 1e3:.2f} ms; HTTP seam adds "
        f"{(t_http - t_replay) * 1e3:.2f} ms ({t_http / t_replay:.1f}x), "
        f"{(t_http - t_replay) / 2.566 * 100:.3f}% of the fastest real inference (2,566 ms)"
    )

    slot = 0.05
    waited = queueing(slot)
    print(
        f"queueing:     waiter's vlm_queue_ms {waited:.1f} ms for a {slot * 1e3:.0f} ms "
        f"inference slot (ratio {waited / (slot * 1e3):.2f})"
    )
