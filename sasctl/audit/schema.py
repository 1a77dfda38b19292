"""The audit JSON Schema, compiled once.

Two validators over the same schema file: `fastjsonschema` compiled to Python code answers
"valid?" at tens of thousands of records per second; only a record it rejects goes through
`jsonschema` (Draft 2020-12), which lists every error with its JSON pointer.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import fastjsonschema
import jsonschema
import orjson

SCHEMA_FILE = "audit_v2.json"


@dataclass(frozen=True, slots=True)
class SchemaViolation:
    """One schema error: where in the record, and what is wrong."""

    pointer: str
    message: str


@cache
def audit_schema() -> dict[str, Any]:
    """The packaged `audit_v2.json` (the repository's `schemas/audit_v2.json`)."""
    data = (resources.files("sasctl.audit") / "schema" / SCHEMA_FILE).read_bytes()
    schema: dict[str, Any] = orjson.loads(data)
    return schema


@cache
def _fast() -> Callable[[Any], Any]:
    validate: Callable[[Any], Any] = fastjsonschema.compile(audit_schema())
    return validate


@cache
def _full() -> jsonschema.Draft202012Validator:
    schema = audit_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _pointer(path: Any) -> str:
    parts = [str(p).replace("~", "~0").replace("/", "~1") for p in path]
    return "/" + "/".join(parts) if parts else ""


def violations(record: Any) -> list[SchemaViolation]:
    """Every schema error of a record (empty when valid), deepest first, in a stable order."""
    try:
        _fast()(record)
        return []
    except fastjsonschema.JsonSchemaValueException:
        pass
    found: dict[tuple[str, str], None] = {}
    for err in _full().iter_errors(record):
        # if/then and $ref wrap the useful errors; report the leaves.
        leaves = list(_leaves(err))
        for leaf in leaves:
            found[(_pointer(leaf.absolute_path), leaf.message)] = None
    if not found:  # the fast validator was stricter than the reference one: say so, never hide it
        found[("", "rejected by the compiled validator")] = None
    return [SchemaViolation(p, m) for p, m in sorted(found)]


def _leaves(err: jsonschema.ValidationError) -> Any:
    if not err.context:
        yield err
        return
    for sub in err.context:
        yield from _leaves(sub)
