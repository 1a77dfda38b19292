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
MAX_MESSAGE = 160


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
def _fast() -> dict[str, Callable[[Any], Any]]:
    """One compiled validator per record type: dispatching on `_type` in Python skips the
    schema's if/then chain, whose failing branches cost an exception each."""
    schema = audit_schema()
    compiled: dict[str, Callable[[Any], Any]] = {}
    for kind in schema["properties"]["_type"]["enum"]:
        sub = {k: v for k, v in schema.items() if k not in ("allOf", "properties", "required")}
        compiled[kind] = fastjsonschema.compile({**sub, "$ref": f"#/$defs/{kind}"})
    return compiled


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
    kind = record.get("_type") if isinstance(record, dict) else None
    fast = _fast().get(kind) if isinstance(kind, str) else None
    if fast is not None:
        try:
            fast(record)
            return []
        except fastjsonschema.JsonSchemaValueException:
            pass
    found: dict[str, list[jsonschema.ValidationError]] = {}
    for err in _full().iter_errors(record):
        for leaf in _leaves(err):
            found.setdefault(_pointer(leaf.absolute_path), []).append(leaf)
    if not found:  # the fast validator was stricter than the reference one: say so, never hide it
        return [SchemaViolation("", "rejected by the compiled validator")]
    return [SchemaViolation(p, m) for p in sorted(found) for m in _messages(found[p])]


def _is_null_branch(err: jsonschema.ValidationError) -> bool:
    return err.validator == "type" and err.validator_value == "null"


def _messages(errs: list[jsonschema.ValidationError]) -> list[str]:
    """Useful messages at one pointer: no "is not null" from `anyOf [X, null]`, one type error."""
    useful = [e for e in errs if not _is_null_branch(e)] or errs
    out: list[str] = []
    seen_type = False
    for e in useful:
        if e.validator == "type":
            if seen_type:
                continue
            seen_type = True
        msg = e.message if len(e.message) <= MAX_MESSAGE else e.message[: MAX_MESSAGE - 1] + "…"
        if msg not in out:
            out.append(msg)
    return out


def _leaves(err: jsonschema.ValidationError) -> Any:
    """The innermost errors; in `anyOf [X, null]` the "is not null" branch is noise, drop it."""
    if not err.context:
        yield err
        return
    subs = [e for e in err.context if not _is_null_branch(e)] or list(err.context)
    for sub in subs:
        yield from _leaves(sub)
