"""M1-M5 and the digest of a twelve-decision log set, every value computed by hand.

The logs are in tests/memory_logs.py (`hand_logs`). Two robots: xplorer-b asks for the
radiator and, three times, to "sit and relax" (twice by the VLM to node 9, once by the M3
preference); xplorer-c asks the same in other words (the VLM sends it to node 15), goes to
cb204 three times (rerouted once, blocked once), has one failed escalation, and learns
"go to the male ward" (two L3b resolutions to node 0, then one M3 preference).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import orjson
import pytest

from sasctl.audit import read_logs
from sasctl.env import Environment, Promotion, default_env
from sasctl.extract import ExtractOptions, Memory, extract_memory
from sasctl.extract.model import options_from
from tests.memory_logs import MALE, RELAX, hand_logs

BOTH = ("xplorer-b", "xplorer-c")


@pytest.fixture(scope="module")
def env() -> Environment:
    return default_env()


@pytest.fixture(scope="module")
def memory(tmp_path_factory: pytest.TempPathFactory, env: Environment) -> Memory:
    logs = hand_logs(tmp_path_factory.mktemp("hand"))
    return extract_memory(read_logs(logs), env, ExtractOptions(env.policy.promotion, BOTH))


def m1(memory: Memory, obj_id: str) -> dict[str, Any]:
    return next(r for r in memory.m1 if r["obj_id"] == obj_id)


def test_m1_radiator(memory: Memory) -> None:
    r = m1(memory, "radiator_main")
    # four visits to node 9; confirmed twice; the 0 s navigation is not a time; scores
    # HIGH 1 + HIGH 1 + MEDIUM 0.5 + none 0 = 2.5 / 4 = 0.625 > 0.5 -> HIGH
    assert r["visit_count"] == 4 and r["success_rate"] == 0.5
    assert r["mean_nav_time_s"] == 30.0 and r["mean_confidence"] == "HIGH"
    assert r["last_observed"] == 1040.0 and r["unreliable"] is False
    # "radiator" is part of the class name, "radiator_main" is not (the published rule)
    assert r["position_distribution"] == {"center": 2, "left": 1}
    assert r["visit_count_by_platform"] == {"xplorer-b": 4}
    assert r["success_rate_by_platform"] == {"xplorer-b": 0.5}
    assert r["coordinates"] == [4.5, -0.8] and r["attributes"]["seating"] is True


def test_m1_other_pois(memory: Memory) -> None:
    cb204 = m1(memory, "lab_cb204")
    # three visits: confirmed, no confirmation, failed -> 1/3; score (1 + 0 + 0.5) / 3 = 0.5
    assert cb204["visit_count"] == 3 and cb204["success_rate"] == 0.33
    assert cb204["mean_nav_time_s"] == 30.0 and cb204["mean_confidence"] == "LOW"
    chair = m1(memory, "lab_chair")
    assert chair["visit_count"] == 1 and chair["unreliable"] is True
    assert chair["position_distribution"] == {"left": 1} and chair["mean_confidence"] == "LOW"
    men = m1(memory, "restroom_men")
    assert men["visit_count"] == 3 and men["success_rate"] == 1.0
    assert men["position_distribution"] == {}  # pose-based: nothing was seen
    never = m1(memory, "lab_cb202")
    assert never["visit_count"] == 0 and never["unreliable"] is True
    assert never["success_rate"] is None and never["mean_nav_time_s"] is None
    assert never["mean_confidence"] is None and never["last_observed"] is None
    assert never["visit_count_by_platform"] == {} and never["position_distribution"] == {}
    assert [r["obj_id"] for r in memory.m1] == [p.obj_id for p in default_env().pois]


def test_m2_one_pattern(memory: Memory) -> None:
    # node 9: three visual observations, all within Jaccard 0.5 of the first; node 5 has two
    # (too few); node 0's are pose-based (not visual); node 15 has one.
    assert memory.m2 == [
        {
            "pattern_id": "pattern_node9_c0",
            "node_id": 9,
            "description": "above floor mounted radiator wall",
            "keywords": ["above", "floor", "mounted", "radiator", "wall"],
            "sample_text": "radiator mounted on wall above tiled floor",
            "confidence": 1.0,
            "observations": 3,
            "total_visits": 3,
            "evidence_seqs": [1, 2, 3],
            "last_updated": 1030.0,
        }
    ]


def test_m3_records(memory: Memory) -> None:
    assert memory.m3 == [
        {
            "instruction_key": ["relax", "sit", "somewhere", "take"],
            "instruction_examples": [RELAX, "sit and relax, take me somewhere I can"],
            "resolved_node_id": 9,
            "frequency": 4,
            "consistency": 0.75,
            "method_distribution": {"L3a_m3_preference": 1, "L3b_vlm": 3},
            "last_resolution_method": "L3b_vlm",
            "last_seen": 2010.0,
            "ready_for_l3a_promotion": False,  # 3 of 4 to node 9 < 0.80
        },
        {
            "instruction_key": ["male", "ward"],
            "instruction_examples": [MALE, "Go to the MALE ward!"],
            "resolved_node_id": 0,
            "frequency": 3,
            "consistency": 1.0,
            "method_distribution": {"L3a_m3_preference": 1, "L3b_vlm": 2},
            "last_resolution_method": "L3a_m3_preference",
            "last_seen": 3060.0,
            "ready_for_l3a_promotion": True,
        },
        {
            "instruction_key": ["cb204"],
            "instruction_examples": ["go to cb204"],
            "resolved_node_id": 5,
            "frequency": 2,  # the third was blocked by the validator: no evidence
            "consistency": 1.0,
            "method_distribution": {"L3a_deterministic": 2},
            "last_resolution_method": "L3a_deterministic",
            "last_seen": 3070.0,
            "ready_for_l3a_promotion": False,  # deterministic: no L3b resolution
        },
        {
            "instruction_key": ["radiator"],
            "instruction_examples": ["go to the radiator"],
            "resolved_node_id": 9,
            "frequency": 1,
            "consistency": 1.0,
            "method_distribution": {"L3a_deterministic": 1},
            "last_resolution_method": "L3a_deterministic",
            "last_seen": 1010.0,
            "ready_for_l3a_promotion": False,
        },
    ]


def test_m3_thresholds_are_overridable(tmp_path: Path, env: Environment) -> None:
    log = read_logs(hand_logs(tmp_path))
    loose = options_from(env.policy.promotion, min_consistency=0.7)
    ready = {
        tuple(r["instruction_key"])
        for r in extract_memory(log, env, loose).m3
        if r["ready_for_l3a_promotion"]
    }
    assert ready == {("male", "ward"), ("relax", "sit", "somewhere", "take")}
    strict = ExtractOptions(Promotion(min_frequency=3, min_consistency=0.8, min_l3b=3))
    assert not any(r["ready_for_l3a_promotion"] for r in extract_memory(log, env, strict).m3)


def test_promotion_needs_an_l3b_resolution_to_the_dominant_node(
    tmp_path: Path, env: Environment
) -> None:
    # "sit and relax": dominant node 9 has 2 L3b resolutions; with min_l3b=3 it fails even
    # though the key has 3 L3b resolutions in all (the third went to node 15).
    opts = ExtractOptions(Promotion(min_frequency=1, min_consistency=0.5, min_l3b=3))
    relax = extract_memory(read_logs(hand_logs(tmp_path)), env, opts).m3[0]
    assert relax["method_distribution"]["L3b_vlm"] == 3
    assert relax["ready_for_l3a_promotion"] is False


def test_m4_latest_startup_per_platform(memory: Memory) -> None:
    assert list(memory.m4) == ["xplorer-b", "xplorer-c"]
    c = memory.m4["xplorer-c"]
    assert c["navigator_version"] == "v4.9" and c["last_startup"] == 3000.0
    assert c["platform"] == "xplorer-c" and c["context_server"] == "http://xplorer-c:8080"
    assert c["static_objects_count"] == 18 and c["pois_classified_count"] == 18
    assert c["signature_distribution"] == {"none": 2, "landmark": 15, "contextual": 1}
    assert c["category_distribution"] == {"infrastructure": 6, "safety": 3, "environmental": 9}
    assert memory.m4["xplorer-b"]["navigator_version"] == "v4.8"


def test_m5_anomalies_and_order(memory: Memory) -> None:
    m5 = memory.m5
    assert m5.height == 12 and m5["timestamp"].is_sorted()
    flags = dict(zip(m5["timestamp"].to_list(), m5["anomalies"].to_list(), strict=True))
    assert flags[1020.0] == ["vlm_parse_error"]  # confirmation reply only partly parsed
    assert flags[1030.0] == ["confirmation_failed"]
    assert flags[3010.0] == ["rerouted"]
    assert flags[3020.0] == ["vlm_parse_error", "escalation_failed"]
    assert flags[3030.0] == ["validation_blocked"]
    assert sum(1 for f in flags.values() if f) == 7
    first = m5.row(0, named=True)
    # the join keys back to the audit record (parquet M5 carries them; the JSONL does not)
    assert first.pop("file").endswith("audit_b.jsonl") and first.pop("line") == 3
    assert first.pop("session_id") == "audit_b"
    assert first == {
        "timestamp": 1010.0,
        "platform_id": "xplorer-b",
        "instruction": "go to the radiator",
        "resolution_method": "L3a_deterministic",
        "node_id": 9,
        "node_name": "node_9",
        "outcome": "mission_complete",
        "duration_s": 20.0,
        "vlm_ms": 0.0,
        "confirmed": True,
        "confidence": "HIGH",
        "confirmation_method": "vlm_landmark",
        "signature_type": "landmark",
        "anomalies": [],
    }


def test_without_platforms_no_breakdown(tmp_path: Path, env: Environment) -> None:
    mem = extract_memory(read_logs(hand_logs(tmp_path)), env, ExtractOptions())
    assert "visit_count_by_platform" not in mem.m1[0]
    assert list(mem.m4) == ["xplorer-b", "xplorer-c"]  # every platform that started


def test_named_platform_without_startup_warns(tmp_path: Path, env: Environment) -> None:
    opts = ExtractOptions(platforms=("xplorer-b", "xplorer-z"))
    mem = extract_memory(read_logs(hand_logs(tmp_path)), env, opts)
    assert list(mem.m4) == ["xplorer-b"]
    assert any("xplorer-z" in w for w in mem.warnings)


def test_digest_of_the_hand_set(tmp_path: Path) -> None:
    from sasctl.digest.run import digest_memory
    from sasctl.extract import run_extract

    env = default_env()
    run_extract(hand_logs(tmp_path / "logs"), tmp_path / "mem", env, ExtractOptions(platforms=BOTH))
    path, d = digest_memory(tmp_path / "mem")
    assert orjson.loads(path.read_bytes()) == {
        "generated_at": "1970-01-01T00:51:10.000000Z",  # the latest decision, t = 3070 s
        "platforms": ["xplorer-b", "xplorer-c"],
        "navigator_version": "v4.9",
        "global_stats": {"total_tasks": 12, "success_rate": 0.5},
        "top_entities": [
            {"obj_id": "radiator_main", "node_id": 9, "visits": 4, "success_rate": 0.5,
             "sig_type": "landmark"},
            {"obj_id": "restroom_men", "node_id": 0, "visits": 3, "success_rate": 1.0,
             "sig_type": "none"},
            {"obj_id": "lab_cb204", "node_id": 5, "visits": 3, "success_rate": 0.33,
             "sig_type": "landmark"},
            {"obj_id": "lab_chair", "node_id": 15, "visits": 1, "success_rate": 0.0,
             "sig_type": "landmark"},
        ],
        "top_patterns": [
            {"node_id": 9, "description": "above floor mounted radiator wall", "confidence": 1.0}
        ],
        "l3a_promotions_ready": [
            {"instruction_examples": [MALE, "Go to the MALE ward!"], "node_id": 0, "frequency": 3}
        ],
    }  # fmt: skip
    assert d.md5 == hashlib.md5(path.read_bytes()).hexdigest() and d.size == path.stat().st_size


def test_blocked_resolutions_never_build_a_preference(tmp_path: Path, env: Environment) -> None:
    # A model that hallucinates node 99 three times: the validator blocks each one, so the
    # mapping must not reach M3 (let alone be promoted to Step 0).
    from tests.memory_logs import decision, startup, write_log

    recs = [startup(1000.0, "xplorer-c")] + [
        decision(
            1001.0 + i,
            i + 1,
            "take me to the lounge",
            "L3b_vlm",
            99,
            "xplorer-c",
            allowed=False,
            nav_s=None,
        )
        for i in range(3)
    ]
    log = write_log(tmp_path / "audit_blocked.jsonl", recs)
    m3 = extract_memory(read_logs([log]), env, ExtractOptions(env.policy.promotion)).m3
    assert m3 == []
