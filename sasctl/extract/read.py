"""Read a memory directory (M1..M5, JSONL or parquet) back into a `Memory`.

The inverse of `write.write_memory`. Only the fields the digest uses are checked; a defect
names file, line and field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import polars as pl

from sasctl.errors import DigestError, first_line, located, opt
from sasctl.extract.arrow import from_parquet, plain
from sasctl.extract.files import (
    M1,
    M2,
    M3,
    M4_ALL,
    M5,
    PARQUET_SCHEMAS,
    MemoryFormat,
    memory_path,
)
from sasctl.extract.model import Memory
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


def detect_format(directory: Path) -> MemoryFormat:
    """The format of the snapshot in `directory` (JSONL when both are present)."""
    for fmt in (MemoryFormat.jsonl, MemoryFormat.parquet):
        if memory_path(directory, M5, fmt).is_file():
            return fmt
    if not directory.is_dir():
        raise DigestError(f"{directory}: no such memory directory")
    raise DigestError(
        f"{directory}: no {M5}.jsonl or {M5}.parquet "
        f"(run `sasctl extract LOGS {opt('memory')} {directory}`)"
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
        rows = [plain(stem, r) for r in from_parquet(pl.read_parquet(path)).to_dicts()]
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DigestError(located(path, f"unreadable parquet ({first_line(exc)})")) from None
    return [_check(path, i, r, stem) for i, r in enumerate(rows, 1)]


def _records(directory: Path, stem: str, fmt: MemoryFormat) -> list[dict[str, Any]]:
    path = memory_path(directory, stem, fmt)
    if not path.is_file():
        raise DigestError(located(path, "memory file missing (rerun `sasctl extract`)"))
    return _jsonl(path, stem) if fmt is MemoryFormat.jsonl else _parquet(path, stem)


def _tasks(directory: Path, fmt: MemoryFormat) -> pl.DataFrame:
    path = memory_path(directory, M5, fmt)
    try:
        if path.stat().st_size == 0:
            return from_parquet(pl.DataFrame(schema=PARQUET_SCHEMAS[M5]))
        if fmt is MemoryFormat.jsonl:
            return _check_tasks(path, pl.read_ndjson(path, infer_schema_length=None))
        return _check_tasks(path, from_parquet(pl.read_parquet(path)))
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DigestError(
            located(path, f"cannot read the task history ({first_line(exc)})")
        ) from None


def _check_tasks(path: Path, m5: pl.DataFrame) -> pl.DataFrame:
    """The M5 columns the digest reads: present, and `timestamp` a Unix time it can date.

    (The digest's generated_at is the latest timestamp as a date: a string, or 1e20, has none,
    and a missing `confirmed` would silently make the success rate 0.)
    """
    if m5.height == 0:
        return m5
    for name in ("confirmed", "timestamp"):
        if name not in m5.columns:
            raise DigestError(located(path, "column missing from every record", field=name))
    ts = m5["timestamp"]
    if not ts.dtype.is_numeric():
        raise DigestError(
            located(path, f"{ts.dtype} values, not a Unix time in seconds", field="timestamp")
        )
    bad = m5.filter(
        ~pl.col("timestamp").is_between(0, MAX_UNIX_S) & pl.col("timestamp").is_not_null()
    )
    if bad.height:
        value = bad["timestamp"][0]
        raise DigestError(
            located(path, f"{value!r} is not a Unix time in seconds", field="timestamp")
        )
    return m5


def read_memory(directory: Path) -> Memory:
    """Load the snapshot in `directory` (the format it was written in)."""
    fmt = detect_format(directory)
    m1, m2, m3, m4 = (_records(directory, s, fmt) for s in (M1, M2, M3, M4_ALL))
    return Memory(
        m1=m1,
        m2=m2,
        m3=m3,
        m4={r["platform"]: r for r in sorted(m4, key=lambda r: str(r["platform"]))},
        m5=_tasks(directory, fmt),
    )
