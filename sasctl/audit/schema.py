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
from typing import TYPE_CHECKING, Any

import orjson

if TYPE_CHECKING:
    import jsonschema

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


def _decider(cond: Any, field: str) -> Callable[[Any], bool] | None:
    """The test of an `if` that asks only for `field` being present with a const/enum value."""
    if not isinstance(cond, dict) or set(cond) != {"properties", "required"}:
        return None
    props, required = cond["properties"], cond["required"]
    if required != [field] or not isinstance(props, dict) or set(props) != {field}:
        return None
    test = props[field]
    if isinstance(test, dict) and set(test) == {"const"}:
        return lambda v: bool(v == test["const"])
    if isinstance(test, dict) and set(test) == {"enum"} and isinstance(test["enum"], list):
        return lambda v: v in test["enum"]
    return None


def specialised(defn: dict[str, Any], field: str, value: str) -> dict[str, Any]:
    """`defn` for records whose `field` is the string `value`: every `if` that asks only for
    that field replaced by the branch it takes (so a valid record raises no exception inside
    the compiled validator, which costs a failed branch each)."""
    keep: list[Any] = []
    for clause in defn.get("allOf", []):
        decide = None
        if isinstance(clause, dict) and "if" in clause and set(clause) <= {"if", "then", "else"}:
            decide = _decider(clause["if"], field)
        if decide is None:
            keep.append(clause)
            continue
        branch = clause.get("then") if decide(value) else clause.get("else")
        if branch is not None:
            keep.append(branch)
    out = {k: v for k, v in defn.items() if k != "allOf"}
    return {**out, "allOf": keep} if keep else out


def discriminator(defn: dict[str, Any]) -> str | None:
    """The one field every `if` of `defn`'s allOf asks about (resolution_method), or None."""
    fields = set()
    for clause in defn.get("allOf", []):
        cond = clause.get("if") if isinstance(clause, dict) else None
        if not isinstance(cond, dict) or not isinstance(cond.get("required"), list):
            continue
        if len(cond["required"]) == 1 and _decider(cond, cond["required"][0]) is not None:
            fields.add(cond["required"][0])
    return fields.pop() if len(fields) == 1 else None


def _compile(kind: str, defn: dict[str, Any] | None = None) -> Callable[[Any], Any]:
    import fastjsonschema  # here: a clean log, which the fast check vouches for, never needs it

    schema = audit_schema()
    sub = {k: v for k, v in schema.items() if k not in ("allOf", "properties", "required")}
    if defn is not None:
        sub["$defs"] = {**schema["$defs"], kind: defn}
    return fastjsonschema.compile({**sub, "$ref": f"#/$defs/{kind}"})


@cache
def _fast() -> dict[str, Callable[[Any], Any]]:
    """One compiled validator per record type: dispatching on `_type` in Python skips the
    schema's if/then chain, whose failing branches cost an exception each."""
    return {kind: _compile(kind) for kind in audit_schema()["properties"]["_type"]["enum"]}


@cache
def _fast_for(kind: str, field: str, value: str) -> Callable[[Any], Any]:
    """The validator of `kind` records whose `field` is `value`, compiled on first use."""
    return _compile(kind, specialised(audit_schema()["$defs"][kind], field, value))


@cache
def _fields() -> dict[str, tuple[str, frozenset[str]]]:
    """Record type -> its discriminating field and that field's enum (types that have one)."""
    out: dict[str, tuple[str, frozenset[str]]] = {}
    for kind in audit_schema()["properties"]["_type"]["enum"]:
        defn = audit_schema()["$defs"].get(kind)
        field = discriminator(defn) if isinstance(defn, dict) else None
        values = defn.get("properties", {}).get(field, {}).get("enum") if field else None
        if field is not None and isinstance(values, list):
            out[kind] = (field, frozenset(v for v in values if isinstance(v, str)))
    return out


def _validator(record: dict[str, Any], kind: str) -> Callable[[Any], Any] | None:
    """The specialised validator when the record's discriminating field has a known value."""
    found = _fields().get(kind)
    if found is not None:
        field, values = found
        value = record.get(field)
        if isinstance(value, str) and value in values:
            return _fast_for(kind, field, value)
    return _fast().get(kind)


@cache
def _full() -> jsonschema.Draft202012Validator:
    import jsonschema

    schema = audit_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _pointer(path: Any) -> str:
    parts = [str(p).replace("~", "~0").replace("/", "~1") for p in path]
    return "/" + "/".join(parts) if parts else ""


def violations(record: Any) -> list[SchemaViolation]:
    """Every schema error of a record (empty when valid), deepest first, in a stable order."""
    kind = record.get("_type") if isinstance(record, dict) else None
    fast = _validator(record, kind) if isinstance(kind, str) else None
    if fast is not None:
        from fastjsonschema import JsonSchemaValueException

        try:
            fast(record)
            return []
        except JsonSchemaValueException:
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
