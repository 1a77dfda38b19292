"""The learning cycle end to end (§5.5, Table 10, Table 11), with a fake Ollama and real processes.

Robot C asks the model seven times (node 9 six times, node 15 once), `refresh` promotes the
instruction, robot B resolves it and a paraphrase at Step 0 without asking the model, and
`stats latency` reports the L3b-versus-L3a speedup. Logs go to plain `c_logs/` and `b_logs/`
folders, as a user's would, so `stats latency` is told which is which with --l3b-*/--l3a-*.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from sasctl.audit import read_logs
from sasctl.vlm.fake_ollama import FakeOllama
from sasctl.vlm.script import Script
from tests.conftest import FIXTURES, run_cli

SIT = "Take me somewhere I can sit and relax"
PARAPHRASE = "Take me somewhere quiet to sit and relax"
DELAY_S = 0.05  # each scripted inference takes at least this long


def records(log_dir: Path, kind: str = "decision") -> list[dict[str, Any]]:
    (log,) = sorted(log_dir.glob("*.jsonl"))
    return [r for r in map(json.loads, log.read_text().splitlines()) if r["_type"] == kind]


@pytest.fixture(scope="module")
def cycle(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    """Run the whole cycle once; the tests below check each stage."""
    work = tmp_path_factory.mktemp("cycle")
    items = [json.loads(x) for x in (FIXTURES / "vlm" / "sit_and_relax.jsonl").open()]
    for it in items:
        if "instruction" in it:
            it["delay_s"] = DELAY_S
    with FakeOllama(Script.from_items(items)) as fake:
        (work / "c.txt").write_text(f"{SIT}\n" * 7)
        run_c = run_cli(
            "run", "--cascade", "paper",
            "--platform", "xplorer-c", "--vlm", fake.spec(), "--seed", "3",
            "--logs", str(work / "c_logs"), "--file", str(work / "c.txt"), "-q",
        )  # fmt: skip
        decisions_after_c = fake.count(kind="decision")
        chats_after_c = len(fake.chats())
        refresh = run_cli(
            "refresh", str(work / "c_logs"), "--memory", str(work / "memory"), "-f", "json"
        )
        (work / "b.txt").write_text(f"{SIT}\n{PARAPHRASE}\n")
        run_b = run_cli(
            "run", "--cascade", "paper",
            "--platform", "xplorer-b", "--vlm", fake.spec(), "--seed", "4",
            "--digest", str(work / "memory" / "memory_digest.json"),
            "--logs", str(work / "b_logs"), "--file", str(work / "b.txt"), "-q",
        )  # fmt: skip
        chats_b = fake.chats()[chats_after_c:]
        latency = run_cli(
            "stats", "latency", str(work), "--l3b-session", "c_logs", "--l3b-platform",
            "xplorer-c", "--l3a-session", "b_logs", "--l3a-platform", "xplorer-b", "-f", "json",
        )  # fmt: skip
        unselected = run_cli("stats", "latency", str(work))
        yield {
            "work": work,
            "run_c": run_c,
            "decisions_after_c": decisions_after_c,
            "refresh": refresh,
            "run_b": run_b,
            "chats_b": chats_b,
            "decisions_total": fake.count(kind="decision"),
            "latency": latency,
            "unselected": unselected,
        }


def test_robot_c_asks_the_model_seven_times(cycle: dict[str, Any]) -> None:
    assert cycle["run_c"].returncode == 0, cycle["run_c"].stderr
    assert cycle["decisions_after_c"] == 7
    decs = records(cycle["work"] / "c_logs")
    assert [d["resolution_method"] for d in decs] == ["L3b_vlm"] * 7
    assert [d["node_id"] for d in decs] == [9, 9, 9, 9, 15, 9, 9]  # Table 10
    for d in decs:
        assert d["validation"]["allowed"] is True
        assert d["vlm_response"]["model"] == "qwen3.5:4b"
        assert d["vlm_response"]["options"]["num_ctx"] == 16384
        assert d["vlm_response"]["total_duration"] >= DELAY_S * 1e9
        assert d["timing"]["vlm_ms"] > 0 and d["timing"]["vlm_queue_ms"] >= 0
    (startup,) = records(cycle["work"] / "c_logs", "navigator_startup")
    assert startup["vlm_model"] == "qwen3.5:4b"
    assert startup["ollama_version"] == "0.12.3-fake"
    assert startup["vlm_quantization"] == "Q4_K_M"
    assert run_cli("validate", str(cycle["work"] / "c_logs")).returncode == 0


def test_refresh_promotes_the_instruction(cycle: dict[str, Any]) -> None:
    assert cycle["refresh"].returncode == 0, cycle["refresh"].stderr
    memory = cycle["work"] / "memory"
    (m3,) = [json.loads(x) for x in (memory / "M3_operator_preferences.jsonl").open()]
    assert m3["instruction_examples"] == [SIT]
    assert (m3["frequency"], m3["consistency"], m3["resolved_node_id"]) == (7, 0.86, 9)
    assert m3["ready_for_l3a_promotion"] is True
    digest = json.loads((memory / "memory_digest.json").read_text())
    assert digest["l3a_promotions_ready"] == [
        {"frequency": 7, "instruction_examples": [SIT], "node_id": 9}
    ]


def test_robot_b_resolves_both_at_step_0_without_asking_the_model(cycle: dict[str, Any]) -> None:
    assert cycle["run_b"].returncode == 0, cycle["run_b"].stderr
    decs = records(cycle["work"] / "b_logs")
    assert [d["resolution_method"] for d in decs] == ["L3a_m3_preference"] * 2
    assert [d["node_id"] for d in decs] == [9, 9]
    assert [d["extra"]["resolution_step"] for d in decs] == [0, 0]
    assert [d["extra"]["m3_match_info"]["jaccard_score"] for d in decs] == [1.0, 0.8]
    assert all(d["vlm_response"] is None and d["timing"]["vlm_ms"] == 0 for d in decs)
    # Not one L3b request: the only traffic is the post-arrival landmark confirmation.
    assert cycle["decisions_total"] == 7
    assert [c.kind for c in cycle["chats_b"]] == ["confirm", "confirm"]
    assert [d["confirmation"]["confirmation_method"] for d in decs] == ["vlm_landmark"] * 2
    (startup,) = records(cycle["work"] / "b_logs", "navigator_startup")
    import hashlib

    blob = (cycle["work"] / "memory" / "memory_digest.json").read_bytes()
    assert startup["memory_digest_hash"] == hashlib.md5(blob).hexdigest()
    assert startup["m3_preferences_count"] == 1


def test_stats_latency_reports_the_speedup_of_these_logs(cycle: dict[str, Any]) -> None:
    assert cycle["latency"].returncode == 0, cycle["latency"].stderr
    l3b, l3a = json.loads(cycle["latency"].stdout)
    assert (l3b["n"], l3a["n"]) == (7, 2)
    frame = read_logs([cycle["work"]]).decisions
    vlm = frame.filter(frame["resolution_method"] == "L3b_vlm")["vlm_ms"].mean()
    m3 = frame.filter(frame["resolution_method"] == "L3a_m3_preference")["resolve_ms"].mean()
    assert isinstance(vlm, float) and isinstance(m3, float)
    assert l3b["speedup"] == pytest.approx(vlm / m3)
    assert l3b["mean_ms"] >= DELAY_S * 1000  # every inference slept at least the scripted delay
    assert l3b["speedup"] > 1


def test_stats_latency_without_the_options_names_them_and_what_the_logs_hold(
    cycle: dict[str, Any],
) -> None:
    p = cycle["unselected"]
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1
    assert "latency (L3b): no decisions match (session_a, xplorer-c, scenario S3new, L3b_vlm)" in (
        p.stderr
    )
    assert "(b_logs/xplorer-b: 2, c_logs/xplorer-c: 7)" in p.stderr
    assert "choose with --l3b-session/--l3b-platform (or `all`)" in p.stderr
    assert p.stderr.rstrip().endswith("these logs fit only with --l3b-session c_logs")
