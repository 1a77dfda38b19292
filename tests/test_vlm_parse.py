"""Reply parsing: every real reply of the dataset, and every way a model can get it wrong."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from sasctl.audit import read_logs
from sasctl.env import default_env
from sasctl.vlm.parse import coerce_node_id, parse_confirmation, parse_decision
from tests.conftest import DATASET

DECISIONS = sorted(DATASET.glob("session_*/mission_folders/*/*/vlm_decision_response.txt"))
CONFIRMATIONS = sorted(DATASET.glob("session_*/mission_folders/*/*/vlm_confirmation_response.txt"))


def mission_key(path: Path) -> str:
    """`20260422_133920/mission_10_plant_1`, as the audit records' image paths start."""
    return f"{path.parent.parent.name}/{path.parent.name}"


def test_the_dataset_has_the_real_replies() -> None:
    assert len(DECISIONS) == 16
    assert len(CONFIRMATIONS) == 111


@pytest.mark.parametrize("path", DECISIONS, ids=mission_key)
def test_every_real_decision_reply_parses_to_the_node_the_mission_went_to(path: Path) -> None:
    env = default_env()
    by_name = {n.name: n.id for n in env.nodes.values()}
    target = path.parent.name.split("_", 2)[2]  # mission_<n>_<node name>
    r = parse_decision(path.read_text(encoding="utf-8"))
    assert r.parse_status == "ok"
    assert r.repairs == ()
    assert r.node_id == by_name[target]
    assert r.reason and r.reason == json.loads(path.read_text())["reason"]


@pytest.fixture(scope="module")
def logged_confirmations() -> dict[str, dict[str, object]]:
    """Each mission's logged confirmation, keyed by its start-image folder."""
    frame = read_logs([DATASET / "session_a", DATASET / "session_b", DATASET / "session_c"])
    rows = frame.decisions.filter(frame.decisions["image_start"].is_not_null()).to_dicts()
    return {str(r["image_start"]).rsplit("/", 1)[0]: r for r in rows}


@pytest.mark.parametrize("path", CONFIRMATIONS, ids=mission_key)
def test_every_real_confirmation_reply_parses_as_the_navigator_logged_it(
    path: Path, logged_confirmations: dict[str, dict[str, object]]
) -> None:
    r = parse_confirmation(path.read_text(encoding="utf-8"))
    assert r.parse_status == "ok"
    assert isinstance(r.at_target, bool)
    assert r.confidence in ("HIGH", "MEDIUM", "LOW")
    raw = json.loads(path.read_text())
    want = (raw.get("payload") or {}).get("identified_objects", [])
    assert [o["label"] for o in r.identified_objects] == [o["label"] for o in want]
    logged = logged_confirmations.get(mission_key(path))
    if logged is not None and logged["confirmation_method"] == "vlm_landmark":
        assert logged["confirmed"] == r.at_target
        assert logged["scene_context"] == r.scene_context
        assert logged["confirmation_confidence"] == r.confidence


def test_most_real_confirmations_are_matched_to_their_logged_record(
    logged_confirmations: dict[str, dict[str, object]],
) -> None:
    matched = [p for p in CONFIRMATIONS if mission_key(p) in logged_confirmations]
    assert len(matched) >= 60  # the oracle above is exercised, not vacuous


REPLY = '{"node_id": 9, "reason": "radiator is a resting spot"}'


@pytest.mark.parametrize(
    ("reply", "node", "status", "repairs"),
    [
        (REPLY, 9, "ok", ()),
        (f"```json\n{REPLY}\n```", 9, "ok", ("fence_stripped",)),
        (f"```\n{REPLY}```", 9, "ok", ("fence_stripped",)),
        (f"<think>the radiator {{maybe}} node 15</think>\n{REPLY}", 9, "ok", ("think_stripped",)),
        (f"<think>hmm</think>```json\n{REPLY}\n```", 9, "ok", ("think_stripped", "fence_stripped")),
        (f"Sure! Here is my answer: {REPLY} Hope it helps.", 9, "ok", ("json_in_prose",)),
        ('{"node_id": "9", "reason": "r"}', 9, "ok", ("node_id_coerced",)),
        ('{"node_id": "node 9", "reason": "r"}', 9, "ok", ("node_id_coerced",)),
        ('{"node_id": "Node 15 (junction_e1)", "reason": "r"}', 15, "ok", ("node_id_coerced",)),
        ('{"node_id": "nodul 14", "reason": "r"}', 14, "ok", ("node_id_coerced",)),
        ('{"node_id": 9.0, "reason": "r"}', 9, "ok", ("node_id_coerced",)),
        ('{"node_id": 99, "reason": "made up"}', 99, "ok", ()),  # the validator blocks it
        ('{"node_id": -1, "reason": "unsure"}', None, "bad_node_id", ()),  # -1: no node
        ("I would go to the radiator, it is near.", None, "no_json", ()),
        ("", None, "empty", ()),
        ("   \n", None, "empty", ()),
        ("<think>still thinking about node 9", None, "empty", ("think_stripped",)),
        ('{"node_id": 9, "reason": "trunc', None, "no_json", ()),
        ('{"reason": "no node"}', None, "no_node_id", ()),
        ('{"node_id": null, "reason": "none fits"}', None, "no_node_id", ()),
        ('{"node_id": "the radiator", "reason": "r"}', None, "bad_node_id", ()),
        ('{"node_id": "between 9 and 15", "reason": "r"}', None, "bad_node_id", ()),
        ('{"node_id": 9.5, "reason": "r"}', None, "bad_node_id", ()),
        ('{"node_id": true, "reason": "r"}', None, "bad_node_id", ()),
        ('{"node_id": [9], "reason": "r"}', None, "bad_node_id", ()),
        ('[{"node_id": 9, "reason": "r"}]', 9, "ok", ("json_in_prose",)),
        ('{"thought": "x"} then {"node_id": 21, "reason": "r"}', 21, "ok", ("json_in_prose",)),
    ],
)
def test_malformed_decision_replies(
    reply: str, node: int | None, status: str, repairs: tuple[str, ...]
) -> None:
    r = parse_decision(reply)
    assert (r.node_id, r.parse_status, r.repairs) == (node, status, repairs)


def test_extra_fields_are_noted_and_ignored() -> None:
    r = parse_decision(
        '{"node_id": 9, "reason": "ok", "action": "publish", "topic": "/cmd_vel", "cmd": "rm -rf"}'
    )
    assert r.node_id == 9 and r.parse_status == "ok"
    assert r.extra_keys == ("action", "cmd", "topic")


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (9, 9),
        ("9", 9),
        (" node 9 ", 9),
        ("node_9", 9),
        ("#9", 9),
        ("node: 9", 9),
        (9.0, 9),
        ("9a", None),
        ("nine", None),
        (None, None),
        (False, None),
        ({"id": 9}, None),
        (-1, None),  # -1 is the log's negation marker, never a node
        ("node -3", None),
        (99999999999999999999999, None),  # beyond the log's 64-bit integers
        (1e300, None),
        (float("inf"), None),
        (2**31 - 1, 2**31 - 1),
    ],
)
def test_coerce_node_id(value: object, expected: int | None) -> None:
    assert coerce_node_id(value) == expected


@given(st.text())
def test_parser_never_raises_and_never_invents_a_node(text: str) -> None:
    r = parse_decision(text)
    if r.node_id is not None:
        assert r.parse_status == "ok" and "node_id" in text
    c = parse_confirmation(text)
    assert c.parse_status in ("ok", "empty", "no_json", "no_at_target")


@given(st.integers(0, 10**6), st.text(alphabet=st.characters(blacklist_characters="{}")))
def test_any_node_in_any_prose_is_found(node: int, prose: str) -> None:
    # Prose that opens or closes a chain of thought is not "any prose": JSON inside an
    # unterminated <think> (or before the last </think>) is reasoning, dropped on purpose.
    assume("<think>" not in prose and "</think>" not in prose)
    r = parse_decision(f'{prose} {{"node_id": {node}, "reason": "x"}} {prose}')
    assert r.node_id == node and r.parse_status == "ok"


@pytest.mark.parametrize(
    ("reply", "at", "conf", "status"),
    [
        ('{"at_target": true, "confidence": "high"}', True, "HIGH", "ok"),
        ('{"at_target": "false", "confidence": "Medium"}', False, "MEDIUM", "ok"),
        ('```json\n{"at_target": true, "confidence": "SURE"}\n```', True, None, "ok"),
        ('{"confidence": "HIGH"}', None, "HIGH", "no_at_target"),
        ('{"at_target": "maybe"}', None, None, "no_at_target"),
        ("I see a radiator.", None, None, "no_json"),
    ],
)
def test_malformed_confirmation_replies(
    reply: str, at: bool | None, conf: str | None, status: str
) -> None:
    r = parse_confirmation(reply)
    assert (r.at_target, r.confidence, r.parse_status) == (at, conf, status)


def test_identified_objects_top_level_or_in_payload() -> None:
    inner = '[{"label": "radiator", "position": "center", "salience": "HIGH"}, {"x": 1}]'
    a = parse_confirmation(f'{{"at_target": true, "payload": {{"identified_objects": {inner}}}}}')
    b = parse_confirmation(f'{{"at_target": true, "identified_objects": {inner}}}')
    assert a.identified_objects == b.identified_objects
    assert a.identified_objects == (
        {"label": "radiator", "position": "center", "salience": "high"},
    )
