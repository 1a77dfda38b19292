"""Compile the digest (§5.3) from a memory snapshot: four sections within 2,000 characters.

Top entities (M1, 5 most visited), top patterns (M2, 3 most confident), every promotion
(M3), global stats (M5). Over budget, entities are trimmed to 3 and patterns to 2 (the
paper's rule), then one of each at a time; promotions are never trimmed, and when they
alone exceed the budget the digest is written anyway, with a warning.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from sasctl.digest.budget import BUDGET_CHARS, trim_to_budget
from sasctl.extract.model import Memory

TOP_ENTITIES = 5
TOP_PATTERNS = 3


def serialize(doc: dict[str, Any]) -> bytes:
    """The published digest form: `json.dumps(obj, indent=2)`, no trailing newline."""
    return json.dumps(doc, indent=2).encode()


def iso_utc(ts: float) -> str:
    """A timestamp as the digests write it: `2026-04-23T10:19:36.377832Z`."""
    return datetime.fromtimestamp(ts, UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


@dataclass(frozen=True)
class CompiledDigest:
    """A compiled digest: the document, its bytes and what was trimmed."""

    doc: dict[str, Any]
    data: bytes
    entities: int
    patterns: int
    promotions: int
    warnings: tuple[str, ...] = field(default=())

    @property
    def md5(self) -> str:
        """MD5 of the bytes, as the navigator logs it at startup."""
        return hashlib.md5(self.data).hexdigest()

    @property
    def size(self) -> int:
        """Size in bytes."""
        return len(self.data)

    @property
    def chars(self) -> int:
        """Size in characters (the budget is in characters)."""
        return len(self.data.decode())


def _entities(m1: list[dict[str, Any]]) -> list[dict[str, Any]]:
    visited = [r for r in m1 if r["visit_count"] > 0]
    # sorted() is stable: equal visit counts keep the M1 (POI file) order.
    ranked = sorted(visited, key=lambda r: -r["visit_count"])
    return [
        {
            "obj_id": r["obj_id"],
            "node_id": r["nearest_node_id"],
            "visits": r["visit_count"],
            "success_rate": r.get("success_rate"),
            "sig_type": r["visual_signature_type"],
        }
        for r in ranked[:TOP_ENTITIES]
    ]


def _patterns(m2: list[dict[str, Any]]) -> list[dict[str, Any]]:
    ranked = sorted(m2, key=lambda r: -r["confidence"])
    return [
        {"node_id": r["node_id"], "description": r["description"], "confidence": r["confidence"]}
        for r in ranked[:TOP_PATTERNS]
    ]


def promotions(m3: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """`l3a_promotions_ready`: the ready M3 records, most frequent first (never trimmed)."""
    ready = [r for r in m3 if r["ready_for_l3a_promotion"]]
    ranked = sorted(ready, key=lambda r: -r["frequency"])
    return [
        {
            "instruction_examples": r["instruction_examples"],
            "node_id": r["resolved_node_id"],
            "frequency": r["frequency"],
        }
        for r in ranked
    ]


def _header(mem: Memory, generated_at: str | None) -> dict[str, Any]:
    platforms = sorted(r["platform"] for r in mem.m4.values())
    latest = max(mem.m4.values(), key=lambda r: r.get("last_startup") or 0.0, default=None)
    t = mem.tasks()
    if generated_at is None and t.latest is not None:
        generated_at = iso_utc(t.latest)
    return {
        "generated_at": generated_at,
        "platforms": platforms,
        "navigator_version": latest.get("navigator_version") if latest else None,
        "global_stats": {
            "total_tasks": t.total,
            "success_rate": round(t.confirmed / t.total, 2) if t.total else None,
        },
    }


def compile_digest(
    mem: Memory, generated_at: str | None = None, budget: int = BUDGET_CHARS
) -> CompiledDigest:
    """The digest of a snapshot; `generated_at` defaults to the latest decision's time."""
    head = _header(mem, generated_at)
    entities, patterns, promoted = _entities(mem.m1), _patterns(mem.m2), promotions(mem.m3)

    whole = {
        **head,
        "top_entities": entities,
        "top_patterns": patterns,
        "l3a_promotions_ready": promoted,
    }
    doc, _ = trim_to_budget(whole, budget, lambda d: len(serialize(d).decode()))
    data = serialize(doc)
    warnings: list[str] = []
    if len(data.decode()) > budget:
        warnings.append(
            f"the {len(promoted)} promotions alone take {len(data.decode())} characters, over "
            f"the {budget}-character budget; written in full (promotions are never trimmed)"
        )
    return CompiledDigest(
        doc,
        data,
        len(doc["top_entities"]),
        len(doc["top_patterns"]),
        len(promoted),
        tuple(warnings),
    )
