"""Validators specialised per resolution_method accept what the whole decision schema does."""

from __future__ import annotations

import copy
import itertools
from typing import Any

import fastjsonschema
import pytest

from sasctl.audit import read_lines
from sasctl.audit.schema import _fast, _validator, audit_schema, discriminator, specialised
from tests.conftest import DATASET

AUDITS = (
    sorted(DATASET.glob("session_*/audits/*.jsonl"))
    + sorted(DATASET.glob("session_e/*/logs/*.jsonl"))[::10]
)
METHODS = audit_schema()["$defs"]["decision"]["properties"]["resolution_method"]["enum"]


def _accepts(check: Any, record: dict[str, Any]) -> bool:
    try:
        check(record)
    except fastjsonschema.JsonSchemaValueException:
        return False
    return True


def _variants(rec: dict[str, Any]) -> list[dict[str, Any]]:
    """The record under every method, with the fields the schema's if/then clauses constrain."""
    out = []
    for method, node, step, semantic, outcome in itertools.product(
        METHODS, [None, -1, 0, 7], [None, 3, 7, "absent"], [True, False],
        ["succeeded", "clarification_requested"],
    ):  # fmt: skip
        m = copy.deepcopy(rec)
        m.update(resolution_method=method, node_id=node, nav_outcome=outcome)
        extra = m.setdefault("extra", {})
        if isinstance(extra, dict):
            extra.pop("semantic_match", None)
            if semantic:
                extra["semantic_match"] = {"target": "x"}
            if step == "absent":
                extra.pop("resolution_step", None)
            else:
                extra["resolution_step"] = step
        out.append(m)
    return out


def test_decisions_discriminate_on_resolution_method() -> None:
    assert discriminator(audit_schema()["$defs"]["decision"]) == "resolution_method"
    assert discriminator(audit_schema()["$defs"]["session_start"]) is None


def test_specialised_validators_agree_with_the_whole_schema() -> None:
    generic = _fast()["decision"]
    decisions = [
        r.data for f in AUDITS for r in read_lines(f)
        if not hasattr(r, "kind") and r.data.get("_type") == "decision"
    ]  # fmt: skip
    assert len(decisions) > 150
    seen = {True: 0, False: 0}
    for rec in decisions[:: max(1, len(decisions) // 12)]:
        for m in _variants(rec):
            verdict = _accepts(generic, m)
            assert _accepts(_validator(m, "decision"), m) == verdict, m["resolution_method"]
            seen[verdict] += 1
    assert seen[True] and seen[False]  # both verdicts exercised
    for rec in decisions:  # every real decision: valid both ways
        assert _accepts(_validator(rec, "decision"), rec) and _accepts(generic, rec)


def test_unknown_or_odd_methods_use_the_whole_schema() -> None:
    generic = _fast()["decision"]
    for value in ("L3a_unknown", 7, None):
        assert _validator({"resolution_method": value}, "decision") is generic


def test_specialising_keeps_clauses_it_cannot_decide() -> None:
    odd = {"if": {"properties": {"a": {"minimum": 1}}, "required": ["a"]}, "then": {"x": 1}}
    defn = {
        "allOf": [
            odd,
            {"if": {"properties": {"m": {"const": "k"}}, "required": ["m"]}, "then": {"y": 1},
             "else": {"z": 1}},
        ]
    }  # fmt: skip
    assert specialised(defn, "m", "k") == {"allOf": [odd, {"y": 1}]}
    assert specialised(defn, "m", "other") == {"allOf": [odd, {"z": 1}]}


@pytest.mark.parametrize("method", METHODS)
def test_each_specialised_schema_drops_every_method_clause(method: str) -> None:
    defn = specialised(audit_schema()["$defs"]["decision"], "resolution_method", method)
    assert all("if" not in c for c in defn.get("allOf", []))
