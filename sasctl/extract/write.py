"""Write a memory snapshot: canonical JSONL or parquet, each file atomically."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import IO, Any

import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

from sasctl.audit.timeline import mark
from sasctl.extract.arrow import m5_table, records_table
from sasctl.extract.files import (
    M1,
    M2,
    M3,
    M4_ALL,
    M5,
    MemoryFormat,
    is_memory_file,
    m4_name,
    memory_path,
)
from sasctl.extract.lazy import LazyTasks
from sasctl.extract.model import Memory, published
from sasctl.fileio import atomic_open, jsonl_bytes, write_atomic

PARQUET = {"compression": "zstd", "write_statistics": False}
# pyarrow's default row-group length: a lazy M5 is written in row groups of exactly this many
# rows, so it is byte-identical to the same rows written at once by `pq.write_table`.
ROW_GROUP = 1 << 20


def _write_parquet(path: Path, table: pa.Table) -> None:
    with atomic_open(path) as fh:
        pq.write_table(table, fh, **PARQUET)


def _m5_ndjson(fh: IO[bytes], m5: pl.DataFrame) -> None:
    # Keys in sorted order make polars' NDJSON the canonical form (tested against
    # dumps_canonical); it is an order of magnitude faster than per-row dicts for 1M decisions.
    m5 = published(m5)
    m5.select(sorted(m5.columns)).write_ndjson(fh)


def _write_lazy_m5(path: Path, tasks: LazyTasks, fmt: MemoryFormat) -> None:
    """A dataset's M5, one day at a time (see extract/lazy.py): never all rows in memory."""
    with atomic_open(path) as fh:
        if fmt is MemoryFormat.jsonl:
            for day in tasks.days():
                _m5_ndjson(fh, day)
            return
        writer: pq.ParquetWriter | None = None
        pending: list[pa.Table] = []
        rows = 0
        for day in tasks.days():
            pending.append(m5_table(day))
            rows += day.height
            while rows >= ROW_GROUP:
                whole = pa.concat_tables(pending)
                writer = writer or pq.ParquetWriter(fh, whole.schema, **PARQUET)
                writer.write_table(whole.slice(0, ROW_GROUP))
                pending, rows = [whole.slice(ROW_GROUP)], rows - ROW_GROUP
        rest = pa.concat_tables(pending) if pending else m5_table(tasks.empty())
        if writer is None:
            pq.write_table(rest, fh, **PARQUET)
            return
        if rest.num_rows:
            writer.write_table(rest)
        writer.close()


def _write(
    directory: Path, stem: str, records: list[dict[str, Any]], fmt: MemoryFormat, kind: str = ""
) -> Path:
    path = memory_path(directory, stem, fmt)
    if fmt is MemoryFormat.jsonl:
        write_atomic(path, jsonl_bytes(records))
    else:
        _write_parquet(path, records_table(kind or stem, records))
    return path


def write_memory(
    memory: Memory, directory: Path, fmt: MemoryFormat
) -> tuple[list[Path], list[Path]]:
    """Write M1..M5; remove memory files of an earlier snapshot not rewritten now.

    Returns (written, removed). Only file names this package writes are ever removed, so a
    directory holds exactly one snapshot and `sasctl digest` never reads a stale M4 or format.
    """
    directory.mkdir(parents=True, exist_ok=True)
    # M5 first: a dataset's M5 is computed while it is written and may still be refused
    # (rows out of time order); then nothing of the old snapshot has been replaced yet.
    m5_path = memory_path(directory, M5, fmt)
    if isinstance(memory.m5, LazyTasks):
        _write_lazy_m5(m5_path, memory.m5, fmt)
    elif fmt is MemoryFormat.jsonl:
        with atomic_open(m5_path) as fh:
            _m5_ndjson(fh, memory.m5)
    else:
        _write_parquet(m5_path, m5_table(memory.m5))
    mark("M5 written")
    written = [
        _write(directory, M1, memory.m1, fmt),
        _write(directory, M2, memory.m2, fmt),
        _write(directory, M3, memory.m3, fmt),
        _write(directory, M4_ALL, list(memory.m4.values()), fmt),
    ]
    written += [_write(directory, m4_name(p), [rec], fmt, M4_ALL) for p, rec in memory.m4.items()]
    written.append(m5_path)
    removed = _remove_stale(directory, written)
    return written, removed


def _remove_stale(directory: Path, keep: Iterable[Path]) -> list[Path]:
    keep_set = set(keep)
    stale = [p for p in sorted(directory.iterdir()) if is_memory_file(p) and p not in keep_set]
    for p in stale:
        p.unlink()
    return stale
