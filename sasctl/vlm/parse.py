"""Parse model replies without trusting them (§4.3): the validator, not the model, decides.

Repairs, in order: keep only what follows the last `</think>`, strip markdown fences, find a
JSON object inside surrounding prose, coerce `node_id` from "9" / "node 9". Each repair is
noted; a reply that needs more than that is a failure with a `parse_status`, never a guess.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

_THINK_END = "</think>"
_THINK_OPEN = re.compile(r"<think>.*", re.S)
_FENCE = re.compile(r"```[a-zA-Z0-9_-]*[ \t]*\n?(.*?)```", re.S)
_NODE_TEXT = re.compile(
    r"^\s*(?:(?:node|nodul|nod)\s*[_#:]?\s*)?#?(-?\d+)\s*(?:\([^()]*\))?\s*$", re.I
)
CONFIDENCES = ("HIGH", "MEDIUM", "LOW")


@dataclass(frozen=True, slots=True)
class Extracted:
    """The JSON object found in a reply (or None) and the repairs it took to find it."""

    obj: dict[str, Any] | None
    status: str  # ok | empty | no_json
    repairs: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class DecisionReply:
    """A parsed L3b reply: a node to validate, or a failure status."""

    node_id: int | None
    reason: str
    parse_status: str  # ok | empty | no_json | no_node_id | bad_node_id
    repairs: tuple[str, ...] = ()
    extra_keys: tuple[str, ...] = ()  # fields the model added; logged, never acted on


@dataclass(frozen=True, slots=True)
class ConfirmationReply:
    """A parsed confirmation reply (§4.4)."""

    at_target: bool | None
    confidence: str | None
    scene_description: str | None
    scene_context: str | None
    reasoning: str | None
    identified_objects: tuple[dict[str, str], ...]
    parse_status: str  # ok | empty | no_json | no_at_target
    repairs: tuple[str, ...] = ()


def _objects_in(text: str) -> list[dict[str, Any]]:
    """Every JSON object that starts at some `{` of the text, outermost first."""
    dec = json.JSONDecoder()
    found: list[dict[str, Any]] = []
    end = -1
    for i, ch in enumerate(text):
        if ch != "{" or i < end:
            continue
        try:
            obj, stop = dec.raw_decode(text, i)
        except json.JSONDecodeError:
            continue
        if isinstance(obj, dict):
            found.append(obj)
            end = stop
    return found


def extract_json(reply: str, key: str) -> Extracted:
    """Find the reply's JSON object, preferring one that has `key`."""
    repairs: list[str] = []
    text = reply
    if _THINK_END in text:
        text = text.rsplit(_THINK_END, 1)[1]
        repairs.append("think_stripped")
    elif "<think>" in text:
        # An unterminated chain of thought carries no answer we may use.
        text = _THINK_OPEN.sub("", text)
        repairs.append("think_stripped")
    fenced = _FENCE.findall(text)
    if fenced:
        text = "\n".join(fenced)
        repairs.append("fence_stripped")
    text = text.strip()
    if not text:
        return Extracted(None, "empty", tuple(repairs))
    try:
        whole = json.loads(text)
    except json.JSONDecodeError:
        whole = None
    if isinstance(whole, dict):
        return Extracted(whole, "ok", tuple(repairs))
    objs = _objects_in(text)
    if not objs:
        return Extracted(None, "no_json", tuple(repairs))
    repairs.append("json_in_prose")
    best = next((o for o in objs if key in o), objs[0])
    return Extracted(best, "ok", tuple(repairs))


# Route-graph ids are non-negative (-1 is the log's "negation refused" marker) and must survive
# the audit log's 64-bit integers; anything else from a model is not a node id at all.
MAX_NODE_ID = 2**31 - 1


def coerce_node_id(value: Any) -> int | None:
    """An integer node id from 9, 9.0, "9", "node 9", "nodul 9"; None for anything else."""
    node: int | None = None
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        node = value
    elif isinstance(value, float) and value.is_integer():
        node = int(value)
    elif isinstance(value, str):
        m = _NODE_TEXT.match(value)
        node = int(m.group(1)) if m else None
    return node if node is not None and 0 <= node <= MAX_NODE_ID else None


def _text(v: Any) -> str | None:
    return v.strip() if isinstance(v, str) else None


def parse_decision(reply: str) -> DecisionReply:
    """Parse an L3b reply into a node id (still to be validated) and a reason."""
    ex = extract_json(reply, "node_id")
    if ex.obj is None:
        return DecisionReply(None, "", ex.status, ex.repairs)
    obj = ex.obj
    reason = _text(obj.get("reason")) or _text(obj.get("reasoning")) or ""
    extra = tuple(sorted(k for k in obj if k not in ("node_id", "reason")))
    if "node_id" not in obj or obj["node_id"] is None:
        return DecisionReply(None, reason, "no_node_id", ex.repairs, extra)
    raw = obj["node_id"]
    node = coerce_node_id(raw)
    if node is None:
        return DecisionReply(None, reason, "bad_node_id", ex.repairs, extra)
    repairs = ex.repairs if isinstance(raw, int) else (*ex.repairs, "node_id_coerced")
    return DecisionReply(node, reason, "ok", repairs, extra)


def _bool(v: Any) -> bool | None:
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.strip().lower() in ("true", "yes"):
        return True
    if isinstance(v, str) and v.strip().lower() in ("false", "no"):
        return False
    return None


def _confidence(v: Any) -> str | None:
    s = v.strip().upper() if isinstance(v, str) else None
    return s if s in CONFIDENCES else None


def _identified(obj: dict[str, Any]) -> tuple[dict[str, str], ...]:
    payload = obj.get("payload")
    items = payload.get("identified_objects") if isinstance(payload, dict) else None
    if items is None:
        items = obj.get("identified_objects")
    if not isinstance(items, list):
        return ()
    out = []
    for it in items:
        if not isinstance(it, dict) or not isinstance(it.get("label"), str):
            continue
        row = {"label": it["label"]}
        for k in ("position", "salience"):
            if isinstance(it.get(k), str):
                row[k] = it[k].lower() if k == "salience" else it[k]
        out.append(row)
    return tuple(out)


def parse_confirmation(reply: str) -> ConfirmationReply:
    """Parse a confirmation reply; `at_target` missing or not a boolean is a failure."""
    ex = extract_json(reply, "at_target")
    if ex.obj is None:
        return ConfirmationReply(None, None, None, None, None, (), ex.status, ex.repairs)
    o = ex.obj
    at = _bool(o.get("at_target"))
    return ConfirmationReply(
        at_target=at,
        confidence=_confidence(o.get("confidence")),
        scene_description=_text(o.get("scene_description")),
        scene_context=_text(o.get("scene_context")),
        reasoning=_text(o.get("reasoning")) or _text(o.get("reason")),
        identified_objects=_identified(o),
        parse_status="ok" if at is not None else "no_at_target",
        repairs=ex.repairs,
    )
