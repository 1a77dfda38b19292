"""Write a memory snapshot: canonical JSONL or parquet, each file atomically."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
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


# How often the disk is told to catch up while M5 is being written (see `flushing`).
FLUSH_EVERY_S = 0.1


@contextmanager
def flushing(fh: IO[bytes]) -> Iterator[None]:
    """While the block writes `fh`, a thread has the disk store what is written so far
    (`fdatasync` every FLUSH_EVERY_S), so the fsync that ends an atomic write waits only for the
    last part. M5 at 1M decisions is 357 MB: encoding it and then syncing it took 1.33 s
    (1.23-1.47), with the disk catching up meanwhile 1.00 s (0.93-1.18), same run."""
    stop = threading.Event()

    def flush() -> None:
        while not stop.wait(FLUSH_EVERY_S):
            try:
                os.fdatasync(fh.fileno())
            except (OSError, ValueError):  # the file is closed or cannot sync: the end will say
                return

    thread = threading.Thread(target=flush, name="sasctl-flush", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


def _m5_ndjson(fh: IO[bytes], m5: pl.DataFrame) -> None:
    # Keys in sorted order make polars' NDJSON the canonical form (tested against
    # dumps_canonical); it is an order of magnitude faster than per-row dicts for 1M decisions.
    m5 = published(m5)
    m5.select(sorted(m5.columns)).write_ndjson(fh)


def _write_lazy_m5(path: Path, tasks: LazyTasks, fmt: MemoryFormat) -> None:
    """A dataset's M5, one day at a time (see extract/lazy.py): never all rows in memory."""
    with atomic_open(path) as fh, flushing(fh):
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


class _Abandoned(Exception):
    """Raised inside `atomic_open` to remove the temporary file instead of renaming it."""


class PendingM5:
    """An in-memory M5 computed (`make`: its rows in time order) and written to its temporary
    file on a thread of its own, put in place by `write_memory` (via `commit`) or never (`abort`).

    M5 is the one output as large as the input: its sort, encoding and fsync took ~1.3 s of a
    1M-decision extract, serial after M1..M4 on one core. On this thread they run while this
    process computes M1..M4 (polars and the file writes release the GIL), and nothing of the old
    snapshot is replaced before every category has been computed, as before.
    """

    def __init__(
        self, directory: Path, fmt: MemoryFormat, make: Callable[[], pl.DataFrame]
    ) -> None:
        self.path = memory_path(directory, M5, fmt)
        # The outermost directory atomic_open below will make (None: `directory` exists).
        missing = [d for d in (directory, *directory.parents) if not d.exists()]
        self._made: Path | None = missing[-1] if missing else None
        self._fmt = fmt
        self._make = make
        self._rows: pl.DataFrame | None = None
        self._failed: BaseException | None = None
        self._keep = False
        self._written = threading.Event()  # the rows are known and written (or it failed)
        self._decided = threading.Event()  # commit or abort was called
        self._thread = threading.Thread(target=self._run, name="sasctl-m5", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            self._rows = self._make()
            mark("M5 in time order")
            with atomic_open(self.path) as fh:
                with flushing(fh):
                    if self._fmt is MemoryFormat.jsonl:
                        _m5_ndjson(fh, self._rows)
                    else:
                        pq.write_table(m5_table(self._rows), fh, **PARQUET)
                fh.flush()
                os.fsync(fh.fileno())  # now, beside M1..M4 (atomic_open's own is then free)
                self._written.set()
                self._decided.wait()
                if not self._keep:
                    raise _Abandoned
        except _Abandoned:
            pass
        except BaseException as exc:  # re-raised by rows/commit, in the caller's thread
            self._failed = exc
        finally:
            self._written.set()

    def rows(self) -> pl.DataFrame:
        """M5's rows in time order (waits until they are written); raises what writing raised."""
        self._written.wait()
        if self._failed is not None or self._rows is None:
            self.abort()
            raise self._failed or RuntimeError("M5 was not computed")
        return self._rows

    def commit(self) -> Path:
        """Rename the written file into place (waits for it); raises what writing raised."""
        self.rows()
        self._keep = True
        self._decided.set()
        self._thread.join()
        if self._failed is not None:
            raise self._failed
        mark("M5 written")
        return self.path

    def abort(self) -> None:
        """Remove the temporary file (nothing is replaced), and the directories writing it made
        while they are still empty; a no-op after `commit`."""
        self._decided.set()
        self._thread.join()
        if self._made is None or self._keep:
            return
        made = self.path.parent
        while True:
            try:
                made.rmdir()
            except OSError:  # not empty, or gone: left as it is
                return
            if made == self._made:
                return
            made = made.parent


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
    memory: Memory, directory: Path, fmt: MemoryFormat, pending: PendingM5 | None = None
) -> tuple[list[Path], list[Path]]:
    """Write M1..M5; remove memory files of an earlier snapshot not rewritten now.

    Returns (written, removed). Only file names this package writes are ever removed, so a
    directory holds exactly one snapshot and `sasctl digest` never reads a stale M4 or format.
    `pending`: memory.m5 is already written by it (to `directory` in `fmt`), only put in place.
    """
    directory.mkdir(parents=True, exist_ok=True)
    # M5 first: a dataset's M5 is computed while it is written and may still be refused
    # (rows out of time order); then nothing of the old snapshot has been replaced yet.
    m5_path = memory_path(directory, M5, fmt)
    if pending is not None:
        m5_path = pending.commit()
    elif isinstance(memory.m5, LazyTasks):
        _write_lazy_m5(m5_path, memory.m5, fmt)
    elif fmt is MemoryFormat.jsonl:
        with atomic_open(m5_path) as fh, flushing(fh):
            _m5_ndjson(fh, memory.m5)
    else:
        _write_parquet(m5_path, m5_table(memory.m5))
    if pending is None:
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
