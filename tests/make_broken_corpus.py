"""Write fixtures/logs/broken/: one defect per file, and EXPECTED.json saying where it is.

Run once (`python -m tests.make_broken_corpus`) when the corpus changes; the files are committed.
The base log is real: session C's start records and three session B decisions.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "fixtures" / "logs" / "broken"
AUDITS = ROOT / "fixtures" / "dataset" / "data"


def _base() -> list[dict[str, Any]]:
    head = (AUDITS / "session_c" / "audits" / "pair1_B_fire.jsonl").read_text().splitlines()[:2]
    body = (
        (AUDITS / "session_b" / "audits" / "audit_20260423_143541.jsonl").read_text().splitlines()
    )
    return [json.loads(x) for x in head] + [json.loads(x) for x in body[2:5]]


Mut = Callable[[list[dict[str, Any]]], None]


def _set(line: int, path: str, value: Any) -> Mut:
    def mut(recs: list[dict[str, Any]]) -> None:
        cur = recs[line - 1]
        keys = path.split("/")
        for k in keys[:-1]:
            cur = cur[k]
        cur[keys[-1]] = value

    return mut


def _del(line: int, path: str) -> Mut:
    def mut(recs: list[dict[str, Any]]) -> None:
        cur = recs[line - 1]
        keys = path.split("/")
        for k in keys[:-1]:
            cur = cur[k]
        del cur[keys[-1]]

    return mut


# name -> (mutation of the records, raw-bytes transform, expected {line, pointer|kind, error})
SchemaCase = tuple[Mut, int, str]
SCHEMA_CASES: dict[str, SchemaCase] = {
    "node_id_string": (_set(3, "node_id", "zero"), 3, "/node_id"),
    "node_id_fraction": (_set(4, "node_id", 5.5), 4, "/node_id"),
    "unknown_method": (_set(3, "resolution_method", "L4_magic"), 3, "/resolution_method"),
    "negative_resolve_ms": (_set(5, "timing/resolve_ms", -0.2), 5, "/timing/resolve_ms"),
    "missing_timing": (_del(4, "timing"), 4, ""),
    "empty_platform_id": (_set(3, "platform_id", ""), 3, "/platform_id"),
    "missing_platform_id": (_del(5, "platform_id"), 5, ""),
    "escalated_with_node": (_set(3, "resolution_method", "escalated"), 3, "/node_id"),
    "negation_blocked_node": (
        _set(4, "resolution_method", "L3b_vlm_negation_blocked"),
        4,
        "/node_id",
    ),
    "timestamp_string": (_set(5, "timestamp", "2026-04-23T11:35:41Z"), 5, "/timestamp"),
    "digest_hash_not_md5": (_set(2, "memory_digest_hash", "97241265"), 2, "/memory_digest_hash"),
    "startup_missing_version": (_del(2, "version"), 2, ""),
    "session_missing_id": (_del(1, "session_id"), 1, ""),
    "confirmed_not_bool": (_set(3, "confirmation/confirmed", "yes"), 3, "/confirmation/confirmed"),
    "negative_xy_error": (_set(4, "extra/xy_error_m", -3.0), 4, "/extra/xy_error_m"),
    "validation_missing_allowed": (_del(5, "validation/allowed"), 5, "/validation"),
    "negative_seq": (_set(3, "_seq", -1), 3, "/_seq"),
    "empty_nav_outcome": (_set(4, "nav_outcome", ""), 4, "/nav_outcome"),
    "unknown_record_type": (_set(4, "_type", "telemetry"), 4, "/_type"),
    "missing_type": (_del(3, "_type"), 3, ""),
    "schema_version_word": (_set(2, "audit_schema_version", "two"), 2, "/audit_schema_version"),
    "start_pose_strings": (_set(5, "extra/start_pose", ["0.5", "1.2"]), 5, "/extra/start_pose/0"),
}

# Defects below the schema: (bytes transform, line, kind, is_error)
RawCase = tuple[Callable[[list[bytes]], list[bytes]], int | None, str, bool]
RAW_CASES: dict[str, RawCase] = {
    "truncated_last_line": (
        lambda ls: [*ls[:-1], ls[-1][: len(ls[-1]) // 2]],
        5,
        "truncated_line",
        False,
    ),
    "invalid_utf8": (
        lambda ls: [*ls[:2], ls[2].replace(b"toilet_m", b"toilet_\xff\xfe"), *ls[3:]],
        3,
        "invalid_utf8",
        True,
    ),
    "garbage_line": (lambda ls: [*ls[:3], b"<<< not json >>>", *ls[3:]], 4, "invalid_json", True),
    "array_line": (lambda ls: [*ls[:3], b"[1, 2, 3]", *ls[3:]], 4, "not_an_object", True),
    "blank_line": (lambda ls: [*ls[:3], b"   ", *ls[3:]], 4, "blank_line", False),
    "decision_before_startup": (
        lambda ls: [ls[0], ls[2], ls[1], *ls[3:]],
        2,
        "decision_before_startup",
        False,
    ),
    "empty_file": (lambda ls: [], None, "empty_file", False),
    "unterminated_middle_line": (
        lambda ls: [*ls[:2], ls[2][:-40], *ls[3:]],
        3,
        "invalid_json",
        True,
    ),
}


def main() -> None:
    """Regenerate the corpus."""
    OUT.mkdir(parents=True, exist_ok=True)
    base = _base()
    expected: dict[str, dict[str, Any]] = {}
    for i, (name, (mut, line, pointer)) in enumerate(sorted(SCHEMA_CASES.items()), 1):
        recs = copy.deepcopy(base)
        mut(recs)
        fname = f"s{i:02d}_{name}.jsonl"
        (OUT / fname).write_text("".join(json.dumps(r) + "\n" for r in recs))
        expected[fname] = {"line": line, "pointer": pointer, "error": True}
    lines = [json.dumps(r).encode() for r in base]
    for i, (name, (fn, line, kind, is_error)) in enumerate(sorted(RAW_CASES.items()), 1):
        out = fn(list(lines))
        blob = b"\n".join(out) + (b"" if name == "truncated_last_line" or not out else b"\n")
        fname = f"r{i:02d}_{name}.jsonl"
        (OUT / fname).write_bytes(blob)
        expected[fname] = {"line": line, "kind": kind, "error": is_error}
    (OUT / "EXPECTED.json").write_text(json.dumps(expected, indent=2, sort_keys=True) + "\n")
    print(f"{len(expected)} broken logs in {OUT}")


if __name__ == "__main__":
    main()
