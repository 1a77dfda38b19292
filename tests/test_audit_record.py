"""One decision record: the schema, the writer and the reader derive from one field table."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import orjson
import pytest

from sasctl.audit import columns
from sasctl.audit.record import (
    DECISION_FIELDS,
    ESCALATED_METHODS,
    L3A_METHODS,
    LOGGED_METHODS,
    Decision,
    Kind,
    Method,
    Outcome,
    decision_record,
)
from sasctl.audit.schema import violations
from sasctl.env import Pose

SCHEMA = orjson.loads(Path("schemas/audit_v2.json").read_bytes())
DEFS = SCHEMA["$defs"]
# The schema object each table prefix refers to.
OBJECT_DEFS = {
    (): "decision",
    ("validation",): "validation",
    ("timing",): "timing",
    ("confirmation",): "confirmation",
    ("extra",): "extra",
    ("extra", "m3_match_info"): "m3_match_info",
    ("extra", "semantic_match"): "semantic_match",
}


def _children(prefix: tuple[str, ...]) -> dict[str, bool]:
    """Field name -> required, of the table's fields directly under `prefix`."""
    found: dict[str, bool] = {}
    for f in DECISION_FIELDS:
        if len(f.path) == len(prefix) + 1 and f.path[: len(prefix)] == prefix:
            found[f.path[-1]] = found.get(f.path[-1], False) or f.required
    return found


@pytest.mark.parametrize("prefix", sorted(OBJECT_DEFS), ids=lambda p: ".".join(p) or "decision")
def test_required_fields_are_the_schemas(prefix: tuple[str, ...]) -> None:
    definition = DEFS[OBJECT_DEFS[prefix]]
    children = _children(prefix)
    assert {k for k, req in children.items() if req} == set(definition.get("required", []))


@pytest.mark.parametrize("prefix", [(), ("extra",)], ids=["decision", "extra"])
def test_every_schema_property_has_a_field(prefix: tuple[str, ...]) -> None:
    # `_unrepresentable` is the writer's note on any record type (audit.loggable), not a field
    props = set(DEFS[OBJECT_DEFS[prefix]]["properties"]) - {"_unrepresentable"}
    assert props | ({"_type"} if not prefix else set()) == set(_children(prefix))


def test_logged_methods_are_the_schemas_enum() -> None:
    enum = DEFS["decision"]["properties"]["resolution_method"]["enum"]
    assert set(enum) == {m.value for m in LOGGED_METHODS}
    assert L3A_METHODS.isdisjoint(ESCALATED_METHODS)
    assert Method.ESCALATE not in LOGGED_METHODS  # the resolver's word, never logged


def test_negation_rule_uses_the_enum_values() -> None:
    rule = orjson.dumps(DEFS["decision"]["allOf"]).decode()
    assert Method.NEGATION_BLOCKED.value in rule and Outcome.CLARIFICATION.value in rule


def test_reader_columns_are_the_tables() -> None:
    table = [
        (f.column, f.read_path)
        for f in DECISION_FIELDS
        if f.column and f.kind not in (Kind.OBJECT, Kind.LIST, Kind.POSE)
    ]
    assert [(name, path) for name, _, path in columns.DECISION] == table
    assert len({name for name, _, _ in columns.DECISION}) == len(columns.DECISION)


def _decision(**kw: Any) -> Decision:
    base: dict[str, Any] = {
        "seq": 3,
        "platform_id": "xplorer-b",
        "instruction": "go to node 5",
        "cycle_number": 1,
        "start_pose": Pose(1.23456, 2.0, 0.5),
        "end_pose": Pose(4.0, 5.0, 0.0),
        "timing": {"resolve_ms": 0.02, "vlm_ms": 0.0, "nav_total_s": 3.5},
    }
    return Decision(**(base | kw))


def test_written_record_validates_and_round_trips_through_the_reader() -> None:
    d = _decision(
        resolution_method=Method.DETERMINISTIC,
        node_id=5,
        node_name="lab_cb204",
        nav_outcome=Outcome.MISSION_COMPLETE,
        timestamp=1776000000.5,
        resolution_step=1,
        xy_error_m=0.123456,
        nav_extra={"battery": 87},
    )
    rec = orjson.loads(orjson.dumps(decision_record(d)))
    assert violations(rec) == []
    assert rec["resolution_method"] == "L3a_deterministic"
    assert rec["extra"]["start_pose"] == [1.2346, 2.0, 0.5]
    assert rec["extra"]["xy_error_m"] == 0.123 and rec["extra"]["battery"] == 87
    row = {name: columns.getter(path)(rec) for name, _, path in columns.DECISION}
    assert (row["resolution_method"], row["node_id"], row["start_x"], row["resolve_ms"]) == (
        "L3a_deterministic",
        5,
        1.2346,
        0.02,
    )


def test_every_required_field_is_written() -> None:
    rec = decision_record(_decision())
    for f in DECISION_FIELDS:
        if f.required and len(f.path) == 1:
            assert f.path[0] in rec, f.path
    assert "xy_error_m" not in rec["extra"]  # omitted when unknown, never invented
    assert rec["nav_outcome"] == "not_executed" and rec["resolution_method"] == "escalated"
