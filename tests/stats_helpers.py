"""Helpers for the stats tests: the dataset analysis (computed once) and tiny synthetic logs."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import orjson

from sasctl.stats.data import Analysis, analyse
from sasctl.stats.results import Results, compute
from tests.conftest import AC_LOGS, Ran, run_cli


@cache
def dataset_analysis() -> Analysis:
    """The 17 public audit logs, classified (read once per test session)."""
    return analyse([AC_LOGS])


@cache
def dataset_results() -> Results:
    """Every table on the public logs."""
    return compute(dataset_analysis())


def decision(instruction: str, method: str, node: int, **extra: Any) -> dict[str, Any]:
    """A minimal decision record."""
    rec: dict[str, Any] = {
        "_type": "decision",
        "timestamp": extra.pop("timestamp", 1.0),
        "instruction": instruction,
        "resolution_method": method,
        "node_id": node,
        "nav_outcome": extra.pop("nav_outcome", "mission_complete"),
        "timing": {
            "resolve_ms": extra.pop("resolve_ms", 0.05),
            "vlm_ms": extra.pop("vlm_ms", 0.0),
            "nav_total_s": 10.0,
        },
        "extra": {"start_pose": list(extra.pop("start_pose", [2.0, 1.6, 0.0])), "xy_error_m": 0.2},
    }
    rec.update(extra)
    return rec


def write_log(
    path: Path,
    platform: str,
    decisions: list[dict[str, Any]],
    version: str = "v4.8",
    schema: str = "2.0",
) -> Path:
    """Write an audit log: session_start, navigator_startup, then the decisions."""
    path.parent.mkdir(parents=True, exist_ok=True)
    head = [
        {
            "_type": "session_start",
            "timestamp": 0.0,
            "session_id": path.stem,
            "platform_id": platform,
        },
        {
            "_type": "navigator_startup",
            "timestamp": 0.5,
            "platform_id": platform,
            "version": version,
            "audit_schema_version": schema,
            "memory_status": "loaded",
            "m3_preferences_count": 6,
            "memory_digest_hash": "97241265217eb4b08e26fb718eb21f40",
        },
    ]
    lines = [orjson.dumps(r) for r in head + [{"platform_id": platform, **d} for d in decisions]]
    path.write_bytes(b"\n".join(lines) + b"\n")
    return path


def cli(*args: str) -> Ran:
    """Run the real `sasctl` entry point in-process (fast): exit code, stdout, stderr."""
    return run_cli(*args)
