"""Read a memory directory (M1..M5, JSONL or parquet) for the digest compiler.

Only the fields the digest uses are read and checked; a defect names file, line and field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from sasctl.errors import DigestError, first_line, located
from sasctl.extract.files import M1, M2, M3, M4_ALL, M5, MemoryFormat, memory_path
from sasctl.fileio import read_jsonl

# 9999-12-31T23:59:59Z, the last instant a digest's ISO timestamp can name.
MAX_UNIX_S = 253402300799

REQUIRED: dict[str, dict[str, tuple[type, ...]]] = {
    M1: {
        "obj_id": (str,),
        "nearest_node_id": (int,),
        "visit_count": (int,),
        "visual_signature_type": (str,),
    },
    M2: {"node_id": (int,), "description": (str,), "confidence": (int, float)},
    M3: {
        "instruction_examples": (list,),
        "resolved_node_id": (int,),
        "frequency": (int,),
        "ready_for_l3a_promotion": (bool,),
    },
    M4_ALL: {"platform": (str,)},
}


@dataclass(frozen=True)
class TaskStats:
    """What the digest needs from M5: task count, confirmed count, latest timestamp."""

    total: int
    confirmed: int
    latest: float | None


@dataclass(frozen=True)
class MemorySnapshot:
    """The memory files the digest is compiled from."""

    directory: Path
    fmt: MemoryFormat
    m1: list[dict[str, Any]]
    m2: list[dict[str, Any]]
    m3: list[dict[str, Any]]
    m4: list[dict[str, Any]]
    m5: TaskStats


def detect_format(directory: Path) -> MemoryFormat:
    """The format of the snapshot in `directory` (JSONL when both are present)."""
    for fmt in (MemoryFormat.jsonl, MemoryFormat.parquet):
        if memory_path(directory, M5, fmt).is_file():
            return fmt
    if not directory.is_dir():
        raise DigestError(f"{directory}: no such memory directory")
    raise DigestError(
        f"{directory}: no {M5}.jsonl or {M5}.parquet (run `sasctl extract LOGS --out {directory}`)"
    )


def _check(path: Path, line: int, rec: Any, stem: str) -> dict[str, Any]:
    if not isinstance(rec, dict):
        raise DigestError(located(path, "record is not a JSON object", line))
    for name, types in REQUIRED.get(stem, {}).items():
        v = rec.get(name)
        if (isinstance(v, bool) and bool not in types) or not isinstance(v, types):
            want = " or ".join(t.__name__ for t in types)
            raise DigestError(located(path, f"{v!r} is not {want}", line, name))
    examples = rec.get("instruction_examples", [])
    if not isinstance(examples, list) or not all(isinstance(e, str) for e in examples):
        raise DigestError(located(path, "not a list of strings", line, "instruction_examples"))
    return rec


def _jsonl(path: Path, stem: str) -> list[dict[str, Any]]:
    return [_check(path, no, rec, stem) for no, rec in read_jsonl(path, DigestError)]


def _parquet(path: Path, stem: str) -> list[dict[str, Any]]:
    try:
        rows = pl.read_parquet(path).to_dicts()
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DigestError(located(path, f"unreadable parquet ({first_line(exc)})")) from None
    return [_check(path, i, r, stem) for i, r in enumerate(rows, 1)]


def _records(directory: Path, stem: str, fmt: MemoryFormat) -> list[dict[str, Any]]:
    path = memory_path(directory, stem, fmt)
    if not path.is_file():
        raise DigestError(located(path, "memory file missing (rerun `sasctl extract`)"))
    return _jsonl(path, stem) if fmt is MemoryFormat.jsonl else _parquet(path, stem)


def _task_stats(directory: Path, fmt: MemoryFormat) -> TaskStats:
    path = memory_path(directory, M5, fmt)
    try:
        lf = pl.scan_ndjson(path) if fmt is MemoryFormat.jsonl else pl.scan_parquet(path)
        if path.stat().st_size == 0:
            return TaskStats(0, 0, None)
        row = lf.select(
            total=pl.len(),
            confirmed=pl.col("confirmed").eq_missing(True).sum(),
            latest=pl.col("timestamp").max(),
        ).collect()
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DigestError(
            located(path, f"cannot read the task history ({first_line(exc)})")
        ) from None
    total, confirmed, latest = row.row(0)
    if latest is not None and not (
        isinstance(latest, int | float)
        and not isinstance(latest, bool)
        and 0 <= latest <= MAX_UNIX_S
    ):
        # The digest's generated_at is this time as a date: a string, or 1e20, has none.
        raise DigestError(
            located(
                path, f"latest value {latest!r} is not a Unix time in seconds", field="timestamp"
            )
        )
    return TaskStats(int(total), int(confirmed), latest)


def read_memory(directory: Path) -> MemorySnapshot:
    """Load the snapshot in `directory`."""
    fmt = detect_format(directory)
    return MemorySnapshot(
        directory,
        fmt,
        _records(directory, M1, fmt),
        _records(directory, M2, fmt),
        _records(directory, M3, fmt),
        _records(directory, M4_ALL, fmt),
        _task_stats(directory, fmt),
    )
