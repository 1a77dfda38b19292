"""How an answer was found: the semantic cascade's rewrites in the Resolution, the audit record
(extra.semantic_rewrite, schema 2.2), replay, `resolve --explain` and `--format json`.

Instructions of the other semantic tests (their answers are pinned there), not the evaluation sets'.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sasctl.audit.schema import audit_schema, violations
from sasctl.resolve.types import REWRITE_RULES
from tests.stats_helpers import cli
from tests.test_semantic import MID, semantic_run
from tests.test_semantic_clauses import _pair

# instruction -> the rules the semantic cascade applied before an answer, outermost first
REWRITTEN = {
    "Un coleg mă caută la CB204, dar mai întâi du-mă la radiator": ("goal_clause",),
    "nu la toaleta barbatilor, vreau la toaleta femeilor": ("negation_remainder", "gloss"),
    "I came out of CB204 and need somewhere to sit": ("landmark_set_aside",),
    "the chair along the north window": ("asked_class",),
    "go to CB203 and wait there": ("one_room",),
    "take me to lab 202": ("room_number",),
    "i realy need the toylet": ("respelling",),
    "mi-e frig, unde pot sa ma incalzesc": ("gloss",),
}


@pytest.mark.parametrize("text", sorted(REWRITTEN))
def test_an_answer_after_a_rewrite_names_the_rules_and_the_text_that_answered(text: str) -> None:
    paper, sem = _pair()
    r = sem.resolve(text, MID)
    assert r.node_id is not None and r.instruction == text
    assert r.rewrites == REWRITTEN[text]
    assert r.rewrite == {"rules": list(REWRITTEN[text]), "text": r.resolved_text}
    assert r.resolved_text  # the text the cascade finally answered
    # Algorithm 1 never rewrites.
    assert paper.resolve(text, MID).rewrite is None


def test_a_plain_answer_and_an_escalation_carry_no_rewrite() -> None:
    _, sem = _pair()
    assert sem.resolve("go to cb204", MID).rewrite is None  # Step 2 on the text as given
    assert sem.resolve("I need a seat", MID).rewrite is None  # the step on the text as given
    # A goal clause that cannot be answered escalates; its reason says what was tried.
    r = sem.resolve("Un coleg e la CB204, dar eu vreau la cantină", MID)
    assert r.escalated and r.rewrite is None
    gloss = sem.resolve("nu la toaleta barbatilor, vreau la toaleta femeilor", MID)
    assert gloss.resolved_text == "i want to toilet women"  # the gloss of what negation leaves


def test_the_rule_names_are_the_schemas_enum() -> None:
    rules = audit_schema()["$defs"]["semantic_rewrite"]["properties"]["rules"]["items"]["enum"]
    assert tuple(rules) == REWRITE_RULES


def test_schema_takes_a_rewrite_with_known_rules_only() -> None:
    base = {
        "_type": "decision", "timestamp": 1.0, "platform_id": "xplorer-c", "instruction": "x",
        "resolution_method": "L3a_deterministic", "node_id": 8, "nav_outcome": "mission_complete",
        "timing": {"resolve_ms": 0.1},
        "extra": {"resolution_step": 2,
                  "semantic_rewrite": {"rules": ["room_number"], "text": "lab cb202"}},
    }  # fmt: skip
    assert not violations(base)
    base["extra"]["semantic_rewrite"] = {"rules": ["guess"], "text": "lab cb202"}  # type: ignore[index]
    assert violations(base)
    base["extra"]["semantic_rewrite"] = {"rules": [], "text": "lab cb202"}  # type: ignore[index]
    assert violations(base)
    base["extra"]["semantic_rewrite"] = {"rules": ["gloss"]}  # type: ignore[index]
    assert violations(base)


def test_the_log_records_the_rewrite_and_replay_does_not_call_it_a_disagreement(
    tmp_path: Path,
) -> None:
    mission = "go to cb204\ntake me to lab 202\nnot the chair, take me to the radiator\n"
    logs, recs = semantic_run(tmp_path, mission)
    dec = {r["instruction"]: r for r in recs if r["_type"] == "decision"}
    assert "semantic_rewrite" not in dec["go to cb204"]["extra"]
    lab = dec["take me to lab 202"]
    assert lab["resolution_method"] == "L3a_deterministic" and lab["extra"]["resolution_step"] == 2
    assert lab["extra"]["semantic_rewrite"] == {
        "rules": ["room_number"],
        "text": "take me to lab cb202",
    }
    neg = dec["not the chair, take me to the radiator"]["extra"]["semantic_rewrite"]
    assert neg["rules"] == ["negation_remainder"]
    assert all(not violations(r) for r in recs)
    assert cli("validate", str(logs)).returncode == 0
    # Algorithm 1 cannot reproduce an answer to a rewritten text: not reproducible, not disagree.
    rep = cli("replay", str(logs), "--digest-dir", str(tmp_path), "--format", "json")
    report = json.loads(rep.stdout)
    assert (report["agree"], report["not_reproducible"]) == (1, 2)
    # (the report's `disagree` list holds every entry that did not agree, with its evidence)
    why = {e["instruction"]: e["evidence"]["missing_input"] for e in report["disagree"]}
    assert "(room_number) to 'take me to lab cb202'" in why["take me to lab 202"]
    assert "(negation_remainder)" in why["not the chair, take me to the radiator"]


def test_explain_and_json_show_the_rewrite() -> None:
    text = "take me to lab 202"
    shown = cli("resolve", text, "--cascade", "semantic", "--explain")
    assert "rewritten (room_number), answered 'take me to lab cb202'" in shown.stdout
    js = cli("resolve", text, "--cascade", "semantic", "--format", "json")
    rec = json.loads(js.stdout)
    assert rec["method"] == "L3a_deterministic"
    assert rec["rewrite"] == {"rules": ["room_number"], "text": "take me to lab cb202"}
    plain = json.loads(cli("resolve", "go to cb204", "--cascade", "semantic", "-f", "json").stdout)
    assert "rewrite" not in plain


def test_a_batch_embeds_what_its_rewritten_lines_need_together() -> None:
    texts = [*sorted(REWRITTEN), "I need a seat", "go to cb204"]
    one, many = _pair()[1], _pair()[1]
    singles = [one.resolve(t, MID) for t in texts]
    step = many.semantic
    assert step is not None
    step.load()
    calls: list[int] = []
    encoder = step._encoder
    assert encoder is not None
    encode = encoder.encode
    try:
        encoder.encode = lambda chunk: calls.append(len(chunk)) or encode(chunk)  # type: ignore[method-assign]
        batched = many.resolve_all(texts, MID)
    finally:
        encoder.encode = encode  # type: ignore[method-assign]
    assert [(r.node_id, r.reason, r.rewrites) for r in batched] == [
        (r.node_id, r.reason, r.rewrites) for r in singles
    ]
    # The lines' own texts in one call, then what their rewrites need, together: not one call
    # per rewritten line (DEFER_ROUNDS rounds, and the last embeds as it goes).
    assert len(calls) <= 4 < len([t for t in texts if t in REWRITTEN])
    assert step._deferred is None  # deferral ends with the batch


def test_an_escalation_before_any_scoring_writes_a_valid_log(tmp_path: Path) -> None:
    # The first line loads the model and escalates before scoring (an unknown room): its record
    # has no semantic_match (it once had one holding only the load time, which the schema
    # refuses), and `--explain` no longer fails on it.
    logs, recs = semantic_run(tmp_path, "take me to room CB205\nthe easternmost plant\n")
    assert all("semantic_match" not in r.get("extra", {}) for r in recs if r["_type"] == "decision")
    assert all(not violations(r) for r in recs)
    assert cli("validate", str(logs)).returncode == 0
    shown = cli("resolve", "take me to room CB205", "--cascade", "semantic", "--explain")
    assert shown.returncode == 0 and "unknown_place: cb205" in shown.stdout
