"""Every case of fixtures/hostile/ (tests/make_hostile_corpus.py) through the real CLI, in process.

What must hold for each: the exit code it expects, no traceback, an error that is one line
naming what is wrong; for `run`, an audit log that validates, ends with its shutdown record,
has one decision per instruction, and never moves the robot to a negated or missing node nor
writes outside --logs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from sasctl.audit import read_logs
from sasctl.audit.validate import validate_paths
from sasctl.env import default_env
from sasctl.vlm.parse import parse_decision
from tests.conftest import FIXTURES
from tests.stats_helpers import cli

HOSTILE = FIXTURES / "hostile"
EXPECTED: dict[str, dict[str, Any]] = json.loads((HOSTILE / "EXPECTED.json").read_text())
REPLIES: dict[str, dict[str, Any]] = json.loads((HOSTILE / "replies" / "replies.json").read_text())
MOVED = {"mission_complete", "mission_complete_fallback", "missed"}


def test_the_corpus_is_large_enough() -> None:
    assert len(EXPECTED) >= 300
    kinds = {k.split("/")[0] for k in EXPECTED}
    assert kinds == {
        "maps", "policies", "digests", "memory", "logs", "replies", "instructions", "options"
    }  # fmt: skip


def _argv(case: dict[str, Any], tmp: Path) -> list[str]:
    where = str(HOSTILE / case["id"])
    return [a.replace("{case}", where).replace("{tmp}", str(tmp)) for a in case["argv"]]


def _check_error(ran: Any, case: dict[str, Any]) -> None:
    assert "Traceback" not in ran.stderr, ran.stderr[-2000:]
    want = case["exit"]
    if want == -1:  # decided by the schema: valid or invalid, either way reported cleanly
        assert ran.returncode in (0, 1), ran.stderr
    else:
        assert ran.returncode == want, (ran.returncode, ran.stderr[-500:])
    if ran.returncode == 2:
        lines = ran.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), lines
        assert case["message"] in lines[0], lines[0]
        assert "\x1b" not in lines[0]


def _records(logs: Path) -> list[dict[str, Any]]:
    files = sorted(logs.glob("audit_*.jsonl"))
    assert len(files) == 1, files
    return [json.loads(x) for x in files[0].read_text().splitlines()]


def _check_log(case: dict[str, Any], tmp: Path) -> None:
    want = case["log"]
    logs = tmp / "logs"
    if want.get("none"):
        assert not list(logs.glob("audit_*.jsonl"))  # refused before any log was created
        return
    recs = _records(logs)
    assert recs[-1]["_type"] == "shutdown"  # nothing after the input was lost
    report = validate_paths([logs])
    assert report.valid, [str(e) for f in report.files for e in f.errors][:3]
    decisions = [r for r in recs if r["_type"] == "decision"]
    assert len(decisions) == want["decisions"]
    env = default_env()
    for i, d in enumerate(decisions):
        forbidden = set(d["extra"].get("negation_forbidden_nodes") or [])
        if d["nav_outcome"] in MOVED:
            assert d["node_id"] in env.nodes and d["node_id"] not in forbidden, d
        if d["resolution_method"] == "L3b_vlm_negation_blocked":
            assert d["nav_outcome"] == "clarification_requested"
        outcomes = want.get("outcomes")
        if outcomes and outcomes[i] is not None:
            assert d["nav_outcome"] == outcomes[i], d
        nodes = want.get("nodes")
        if nodes is not None:
            assert d["node_id"] == nodes[i] and d["nav_outcome"] in MOVED, d
        if want.get("nodes", ...) is None and outcomes and outcomes[i] is not None:
            assert d["nav_outcome"] not in MOVED
    # Nothing was written anywhere but the logs directory the user named.
    for p in tmp.rglob("*"):
        assert p.is_relative_to(logs) or p == logs, p


def _check_log_file(case: dict[str, Any], tmp: Path, ran: Any) -> None:
    """The validator and the reader apply one node_id rule."""
    path = HOSTILE / case["id"] / "audit.jsonl"
    doc = json.loads(ran.stdout)
    if case["exit"] == 1:  # a defect the schema must name by its pointer
        assert any(e["pointer"] == "/" + case["pointer"] for e in doc["errors"]), doc["errors"]
    for e in doc["errors"]:  # a line that is no JSON has no pointer; a record error has one
        assert e["pointer"] is not None or "JSON" in e["message"] or "UTF-8" in e["message"], e
    frame = read_logs([path]).decisions
    bad = {e["line"] for e in doc["errors"] if e["pointer"] in ("/node_id", "")}
    for row in frame.select("line", "node_id", "resolution_method").to_dicts():
        if row["line"] in bad:
            continue
        raw = json.loads(path.read_text().splitlines()[row["line"] - 1])
        node = raw.get("node_id")
        if isinstance(node, int | float) and not isinstance(node, bool) and node == int(node):
            assert row["node_id"] == int(node), (row, node)


@pytest.mark.parametrize("cid", sorted(k for k in EXPECTED if not k.startswith("replies/")))
def test_case(cid: str, tmp_path: Path) -> None:
    case = EXPECTED[cid]
    ran = cli(*_argv(case, tmp_path))
    _check_error(ran, case)
    if "log" in case:
        _check_log(case, tmp_path)
    if cid.startswith("logs/"):
        _check_log_file(case, tmp_path, ran)
    if case.get("stdout_has"):
        assert case["stdout_has"] in ran.stdout, ran.stdout


@pytest.mark.parametrize("name", sorted(REPLIES))
def test_reply(name: str) -> None:
    want = REPLIES[name]
    got = parse_decision(want["reply"])
    assert got.parse_status == want["status"], (name, got)
    if got.node_id is not None:
        assert 0 <= got.node_id <= 2**31 - 1
