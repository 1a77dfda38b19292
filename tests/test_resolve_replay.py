"""Replay of the 165 logged decisions of sessions A-C (issue 3, item 6)."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import orjson
import pytest

from sasctl.env import default_env
from sasctl.errors import UsageError
from sasctl.replay.run import replay, version_tuple
from tests.conftest import DATASET, GOLDEN, MEMORY, run_cli
from tests.golden.gen_resolve import replay_json


@pytest.fixture(scope="module")
def report_json() -> dict[str, object]:
    return dict(replay(DATASET, MEMORY, default_env()).as_dict())


def test_every_reproducible_decision_agrees(report_json: dict[str, object]) -> None:
    r = report_json
    assert (r["total"], r["agree"], r["reproducible"], r["not_reproducible"]) == (165, 160, 160, 5)
    assert r["by_session"] == {
        "session_a": {"total": 85, "agree": 80, "disagree": 0, "not_reproducible": 5},
        "session_b": {"total": 76, "agree": 76, "disagree": 0, "not_reproducible": 0},
        "session_c": {"total": 4, "agree": 4, "disagree": 0, "not_reproducible": 0},
    }


def test_the_unreproducible_ones_carry_their_evidence(report_json: dict[str, object]) -> None:
    bad = report_json["disagree"]
    assert isinstance(bad, list) and len(bad) == 5
    for e in bad:
        assert e["verdict"] == "not_reproducible"
        assert e["file"] == "session_a/audits/audit_20260422_133920.jsonl"
        assert e["instruction"] == "Take me to the closest plant"
        assert e["logged"] == {"method": "L3a_deterministic", "node_id": 5, "node_name": "cb204"}
        assert (e["replayed"]["node_id"], e["replayed"]["step"]) == (14, 6)
        ev = e["evidence"]
        assert ev["navigator_version"] == "v4.7.4"
        assert ev["logged_node_hosts_static_instance"] is False
        nearest = ev["static_instances"][0]
        assert nearest["obj_id"] == "plant_5" and nearest["distance_m"] > 4.2
        assert ev["logged_node_distance_m"] < 0.3
        # The session's saved L3b prompts list a YOLO potted plant at node 5, 1.3 m away.
        assert {p["nearest_yolo"]["node_id"] for p in ev["session_prompts"]} == {5}
    assert sorted(e["line"] for e in bad) == [9, 10, 11, 17, 19]


def test_notes_on_agreeing_decisions(report_json: dict[str, object]) -> None:
    notes = {(n["file"], n["line"]): n["note"] for n in report_json["notes"]}
    fire = notes[("session_c/audits/pair1_B_fire.jsonl", 3)]
    assert fire.startswith("jaccard_score: logged 0.857, replayed 0.875")
    plant = notes[("session_a/audits/audit_20260422_133920.jsonl", 15)]
    assert plant.startswith("v4.7.4 Step 6")


def test_digests_are_found_by_md5_and_zero_association_starts_replay_empty(
    report_json: dict[str, object],
) -> None:
    assert report_json["digests"] == {
        "41c0a9e7c78a34df6c0fb4f07f43f1e0": "empty (startup: 0 associations, status loaded)",
        "97241265217eb4b08e26fb718eb21f40": "memory_digest_97241265.json",
        "a18b610f06e9ded2e89f7d64bfc6357c": "memory_digest_a18b610f.json",
    }


def test_a_missing_digest_makes_its_decisions_unreproducible(tmp_path: Path) -> None:
    only_b = tmp_path / "digests"
    only_b.mkdir()
    shutil.copy(MEMORY / "memory_digest_97241265.json", only_b / "renamed.json")
    r = replay(DATASET / "session_a", only_b, default_env())
    missing = [e for e in r.entries if e.evidence.get("missing_input", "").startswith("digest")]
    assert len(missing) == 83  # every session-A decision except the two 0-association ones
    assert r.failures == 0 and r.agree == 2


def test_a_wrong_digest_is_a_disagreement_not_an_excuse(tmp_path: Path) -> None:
    # Session B's hash pointed at session A's digest: its sit-and-relax promotion is absent.
    d = tmp_path / "d"
    d.mkdir()
    blob = (MEMORY / "memory_digest_a18b610f.json").read_bytes()
    (d / "memory_digest.json").write_bytes(blob)
    logs = tmp_path / "session_b"
    shutil.copytree(DATASET / "session_b" / "audits", logs / "audits")
    real = "97241265217eb4b08e26fb718eb21f40"
    fake = hashlib.md5(blob).hexdigest()
    for f in (logs / "audits").glob("*.jsonl"):
        f.write_text(f.read_text().replace(real, fake))
    r = replay(logs, d, default_env())
    assert r.failures > 0
    assert all(e.verdict == "disagree" for e in r.entries if e.verdict != "agree")


def test_the_golden_report_is_current() -> None:
    assert (GOLDEN / "resolve" / "replay.json").read_text() == replay_json()
    orjson.loads((GOLDEN / "resolve" / "replay.json").read_bytes())


def test_bad_paths_are_usage_errors(tmp_path: Path) -> None:
    with pytest.raises(UsageError):
        replay(tmp_path / "nope", MEMORY, default_env())
    with pytest.raises(UsageError):
        replay(DATASET, tmp_path / "nope", default_env())


def test_version_tuple() -> None:
    assert version_tuple("v4.7.4") == (4, 7, 4)
    assert version_tuple("v4.8") == (4, 8)
    assert version_tuple("v4.8-review") == (4, 8)
    assert version_tuple(None) is None and version_tuple("dev") is None


def test_run_and_replay_agree_on_a_blocked_reference_to_a_missing_node(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    done = run_cli("run", "--cascade", "paper",
        "--platform", "xplorer-b", "--logs", str(logs), "--seed", "3", "-q",
                   stdin="go to node 99\ngo to cb204\n")  # fmt: skip
    assert done.returncode == 0, done.stderr
    (log,) = logs.glob("audit_*.jsonl")
    blocked = orjson.loads(log.read_bytes().splitlines()[2])
    assert (blocked["resolution_method"], blocked["node_id"], blocked["nav_outcome"]) == (
        "L3a_deterministic",
        99,
        "blocked",
    )
    r = replay(logs, MEMORY, default_env()).as_dict()
    assert (r["total"], r["agree"], r["disagree"]) == (2, 2, [])
    assert r["notes"] == [
        {
            "file": log.name,
            "line": 3,
            "note": "logged L3a_deterministic to node 99, blocked on node_exists;"
            " the resolver escalates it (unknown_node: 99): the same refusal",
        }
    ]
    cli = run_cli("resolve", "--replay", str(logs), "--digests", str(MEMORY))
    assert cli.returncode == 0, cli.stdout
    # Only cb204 completed on the fast path: the blocked decision never ran.
    stats = run_cli("stats", "fastpath", str(logs), "--format", "json")
    assert stats.returncode == 0, stats.stderr
    (everything, _) = orjson.loads(stats.stdout)
    assert (everything["fast"], everything["n"]) == (1, 2)


def test_a_logged_node_the_resolver_does_reach_is_still_compared(tmp_path: Path) -> None:
    # The agreement is for a blocked missing node only: a log claiming the validator allowed
    # "go to node 99" is a disagreement.
    logs = tmp_path / "logs"
    run_cli(
        "run",
        "--cascade",
        "paper",
        "--platform",
        "xplorer-b",
        "--logs",
        str(logs),
        "-q",
        stdin="go to node 99\n",
    )
    (log,) = logs.glob("audit_*.jsonl")
    lines = log.read_bytes().splitlines()
    rec = orjson.loads(lines[2])
    rec["validation"]["allowed"] = True
    rec["validation"]["checks_failed"] = []
    lines[2] = orjson.dumps(rec)
    log.write_bytes(b"\n".join(lines) + b"\n")
    r = replay(logs, MEMORY, default_env()).as_dict()
    assert r["agree"] == 0 and len(r["disagree"]) == 1
