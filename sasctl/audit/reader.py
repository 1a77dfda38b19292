"""The one reader: audit logs -> the decision frame and the startup frame (DESIGN.md)."""

from __future__ import annotations

from collections.abc import Collection, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from sasctl.audit.arrowio import from_ipc, to_ipc
from sasctl.audit.columns import CONTEXT, DECISION, STARTUP, Column, coercer, getter, schema
from sasctl.audit.dataset import SourceFiles, day_expr, is_dataset, read_dataset, scan_dataset
from sasctl.audit.discover import discover
from sasctl.audit.fastpath import FastFile, Source, clean, read_fast_many
from sasctl.audit.lines import KNOWN_TYPES, Issue, Record, read_lines
from sasctl.audit.pool import (
    POOL_MIN_BYTES,
    Codec,
    check_jobs,
    ordered_map,
    total_bytes,
    units,
)
from sasctl.audit.spill import Spill, write_parts
from sasctl.progress import track


@dataclass
class AuditLog:
    """Everything read from a set of audit logs."""

    files: list[Path]
    decisions: pl.DataFrame
    startups: pl.DataFrame
    issues: list[Issue] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)


def session_group(path: Path) -> str:
    """The dataset session a file belongs to: its nearest `session_*` ancestor, else its folder."""
    for parent in path.parents:
        if parent.name.startswith("session_"):
            return parent.name
    return path.parent.name


class _Columns:
    """Column-wise accumulation: one list per column, coerced as it is appended."""

    def __init__(self, columns: list[Column]) -> None:
        self.columns = columns
        self.data: dict[str, list[Any]] = {name: [] for name, _, _ in columns}
        self._plan = [
            (self.data[name], getter(path), coercer(dtype)) for name, dtype, path in columns if path
        ]

    def append(self, record: dict[str, Any], context: dict[str, Any]) -> None:
        for name, value in context.items():
            self.data[name].append(value)
        for target, get, coerce in self._plan:
            target.append(coerce(get(record)))

    def frame(self) -> pl.DataFrame:
        return pl.DataFrame(self.data, schema=schema(self.columns), strict=False)


Frames = tuple[pl.DataFrame, pl.DataFrame, list[Issue], dict[str, int]]
_str = coercer(pl.String)
_int = coercer(pl.Int64)


def _read_slow(path: Path, group: str, decision: tuple[Column, ...] = tuple(DECISION)) -> Frames:
    """The reference path: one record at a time, in Python (the definition of the frames)."""
    decisions = _Columns(CONTEXT + list(decision))
    startups = _Columns(STARTUP)
    issues: list[Issue] = []
    counts: dict[str, int] = {}
    ctx: dict[str, Any] = {
        "file": str(path),
        "line": 0,
        "session_group": group,
        "session_id": path.stem,
        "schema_version": None,
        "navigator_version": None,
        "memory_digest_hash": None,
        "memory_status": None,
        "m3_preferences_count": None,
    }
    seen_startup = False
    for item in read_lines(path):
        if isinstance(item, Issue):
            issues.append(item)
            continue
        rec: Record = item
        kind = rec.data.get("_type")
        if not isinstance(kind, str) or kind not in KNOWN_TYPES:
            issues.append(
                Issue(
                    rec.file,
                    rec.line,
                    "unknown_type",
                    f"unknown record type {kind!r} skipped",
                    False,
                )
            )
            continue
        counts[kind] = counts.get(kind, 0) + 1
        if kind == "session_start":
            sid = rec.data.get("session_id")
            if isinstance(sid, str) and sid:
                ctx["session_id"] = sid
        elif kind == "navigator_startup":
            seen_startup = True
            d = rec.data
            # Coerced like every column: a wrong type is null (not polars' stringified value).
            ctx.update(
                schema_version=_str(d.get("audit_schema_version")),
                navigator_version=_str(d.get("version")),
                memory_digest_hash=_str(d.get("memory_digest_hash")),
                memory_status=_str(d.get("memory_status")),
                m3_preferences_count=_int(d.get("m3_preferences_count")),
            )
            startups.append(
                d,
                {
                    "file": rec.file,
                    "line": rec.line,
                    "session_group": group,
                    "session_id": ctx["session_id"],
                },
            )
        elif kind == "decision":
            if not seen_startup:
                issues.append(
                    Issue(
                        rec.file,
                        rec.line,
                        "decision_before_startup",
                        "decision before any navigator_startup record",
                        False,
                    )
                )
            ctx["line"] = rec.line
            decisions.append(rec.data, ctx)
    return decisions.frame(), startups.frame(), issues, counts


# Clean files are parsed together until a batch holds this many bytes: small files then cost
# per line, not per file, and memory stays bounded by one batch (plus the frames kept).
BATCH_BYTES = 32 << 20


def _fast_frames(fast: FastFile) -> Frames:
    return fast.decisions, fast.startups, fast.issues, fast.counts


def _read_batch(batch: list[Source], decision: tuple[Column, ...]) -> Iterator[Frames]:
    """A batch of clean files as one fast read; if it declines, each file on its own."""
    if len(batch) > 1:
        fast = read_fast_many(batch, decision)
        if fast is not None:
            yield _fast_frames(fast)
            return
    for src in batch:
        one = read_fast_many([src], decision)
        path = Path(src.name)
        yield _fast_frames(one) if one is not None else _read_slow(path, src.group, decision)


def _read_files(files: list[Path], decision: tuple[Column, ...]) -> Iterator[Frames]:
    """Frames in file order: clean files in batches, the others by the reference path."""
    batch: list[Source] = []
    size = 0
    for path in files:
        group = session_group(path)
        try:
            blob = path.read_bytes()
        except OSError:
            blob = b""  # the reference path reports the unreadable file
        if not clean(blob):
            yield from _read_batch(batch, decision)
            batch, size = [], 0
            yield _read_slow(path, group, decision)
            continue
        batch.append(Source(str(path), blob, group, path.stem))
        size += len(blob)
        if size >= BATCH_BYTES:
            yield from _read_batch(batch, decision)
            batch, size = [], 0
    yield from _read_batch(batch, decision)


def _read_unit(job: tuple[list[Path], tuple[Column, ...]]) -> list[Frames]:
    """One pool worker's share: a run of consecutive files, read as `_read_files` reads them."""
    files, decision = job
    return list(_read_files(files, decision))


def _pack_unit(
    frames: list[Frames],
) -> list[tuple[bytes, pl.DataFrame, list[Issue], dict[str, int]]]:
    """A worker's frames for the trip back: the decision frames as Arrow IPC (audit/arrowio.py;
    pickling them cost this process ~0.5 s of a 1M-decision read), the small rest as it is."""
    return [(to_ipc(d), s, i, c) for d, s, i, c in frames]


def _unpack_unit(
    packed: list[tuple[bytes, pl.DataFrame, list[Issue], dict[str, int]]],
) -> list[Frames]:
    return [(from_ipc(d), s, i, c) for d, s, i, c in packed]


_UNIT_CODEC: Codec[list[Frames]] = Codec(_pack_unit, _unpack_unit)


def _frames(files: list[Path], decision: tuple[Column, ...], jobs: int) -> Iterator[Frames]:
    """`_read_files` over all `files`, on `jobs` processes when the input is big enough.

    Each worker reads whole files (batching ends at its unit's edge, which changes no frame:
    a batch reads exactly like its files one by one) and the units come back in file order, so
    the frames concatenate to the same frame as reading in this process.
    """
    if jobs <= 1 or total_bytes(files) < POOL_MIN_BYTES:
        yield from _read_files(files, decision)
        return
    parts = [(unit, decision) for unit in units(files, jobs, BATCH_BYTES)]
    for done in ordered_map(_read_unit, parts, jobs, steal=True, codec=_UNIT_CODEC):
        yield from done


# Logs beyond this many bytes are not read into one frame by `scan_logs`: each unit's decisions
# are spilled to temporary parquet parts and scanned lazily (audit/spill.py). Below it the frame
# is cheaper to hold than to write and re-read (spilling cost ~1.5x the CPU at 100k decisions),
# and extract's peak, ~1.1x the logs' bytes (1.76 GB for 1.49 GiB of logs), stays under 2 GB.
SPILL_BYTES = 3 << 29  # 1.5 GiB

Tally = tuple[pl.DataFrame, list[Issue], dict[str, int]]  # startups, issues, counts


def _spill_unit(job: tuple[list[Path], tuple[Column, ...], Path, int]) -> Tally:
    """One unit read as `_read_unit` reads it, its decisions written as parts under `root`;
    only the startups (one a session), issues and counts come back."""
    files, decision, root, index = job
    got = _Gather(decision)
    for frames in _read_files(files, decision):
        got.add(*frames)
    log = got.log(files)
    write_parts(root, index, log.decisions)
    return log.startups, log.issues, log.counts


def decision_columns(names: Collection[str] | None) -> tuple[Column, ...]:
    """The DECISION columns named (all when None), in their documented order."""
    if names is None:
        return tuple(DECISION)
    known = {n for n, _, _ in CONTEXT + DECISION}
    unknown = sorted(set(names) - known)
    if unknown:
        raise ValueError(f"no such decision-frame column: {', '.join(unknown)}")
    return tuple(c for c in DECISION if c[0] in names)


def read_logs(
    paths: Iterable[str | Path], columns: Collection[str] | None = None, jobs: int | None = 1
) -> AuditLog:
    """Read every audit log under `paths`; bad lines become issues, never exceptions.

    A directory `sasctl export` wrote is scanned as parquet (`audit/dataset.py`) instead.
    Clean files are read by the msgspec fast path, several at a time (sasctl/audit/fastpath.py),
    the others line by line; both give the same frames. `columns` limits the decision frame to the
    context columns plus those named (a projection: less to parse, the same values). `jobs`
    worker processes parse (None: one per core; the frames are the same for any number; a
    script calling this with more than one needs the `if __name__ == "__main__":` guard).
    """
    jobs = check_jobs(jobs)
    paths = list(paths)
    datasets = [Path(p) for p in paths if is_dataset(Path(p))]
    logs = [p for p in paths if Path(p) not in datasets]
    log_files = discover(logs) if logs or not datasets else []
    files = list(log_files)
    decision = decision_columns(columns)
    got = _Gather(decision)
    for root in datasets:  # an exported parquet dataset: scanned, not parsed
        d, s, sources = read_dataset(root, None if columns is None else [c for c, _, _ in decision])
        got.add(d.select(got.decisions[0].columns), s, [],
                {"decision": d.height, "navigator_startup": s.height})  # fmt: skip
        files += sources
    frames = _frames(log_files, decision, jobs)
    # one Frames per file, in file order: the bar counts files and their records
    for d, s, i, c in track(frames, "reading audit logs", total=len(log_files),
                            records=lambda f: sum(f[3].values())):  # fmt: skip
        got.add(d, s, i, c)
    return got.log(files)


@dataclass
class _Gather:
    """Frames of files, units or datasets added in order, as one AuditLog."""

    decision: tuple[Column, ...]
    decisions: list[pl.DataFrame] = field(default_factory=list)
    startups: list[pl.DataFrame] = field(default_factory=list)
    issues: list[Issue] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:  # the frames' types even when nothing is added
        self.decisions.append(pl.DataFrame(schema=schema(CONTEXT + list(self.decision))))
        self.startups.append(pl.DataFrame(schema=schema(STARTUP)))

    def add(
        self, d: pl.DataFrame | None, s: pl.DataFrame, i: list[Issue], c: dict[str, int]
    ) -> None:
        """One part's frames (None: its decisions are elsewhere), issues and record counts."""
        if d is not None:
            self.decisions.append(d)
        self.startups.append(s)
        self.issues += i
        for k, n in c.items():
            self.counts[k] = self.counts.get(k, 0) + n

    def log(self, files: list[Path]) -> AuditLog:
        """All of it, the frames concatenated."""
        return AuditLog(
            files,
            pl.concat(self.decisions, how="vertical", rechunk=True),
            pl.concat(self.startups, how="vertical", rechunk=True),
            self.issues,
            self.counts,
        )


@dataclass
class AuditScan:
    """Audit logs and exported datasets with the decisions as one lazy plan, never collected.

    What `extract` reads: logs are read into frames as by `read_logs`, a dataset is scanned
    (`audit.dataset.scan_dataset`), and `decisions` is the union with a `date` column (the UTC
    day: a dataset's partition, computed for logs) so that M5 can be written day by day.
    """

    files: Sequence[Path]  # sorted; a dataset's as names (SourceFiles), not a million Paths
    decisions: pl.LazyFrame
    startups: pl.DataFrame
    issues: list[Issue] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    in_memory: pl.DataFrame | None = None  # the decisions, when no input was a dataset
    spill: Spill | None = None  # the temporary parts `decisions` scans, for logs over SPILL_BYTES

    def close(self) -> None:
        """Remove the temporary parts, if the logs were spilled (the plan is unusable after)."""
        if self.spill is not None:
            self.spill.close()


def scan_logs(
    paths: Iterable[str | Path], columns: Collection[str] | None = None, jobs: int | None = 1
) -> AuditScan:
    """Like `read_logs` (`jobs` processes read the logs), but an exported dataset stays a lazy
    scan, and logs of more than SPILL_BYTES are read into temporary parquet parts that the
    plan scans (see AuditScan; `close` it when done)."""
    paths = list(paths)
    datasets = [Path(p) for p in paths if is_dataset(Path(p))]
    logs = [p for p in paths if Path(p) not in datasets]
    log_files = discover(logs) if logs or not datasets else []
    spill = None
    if total_bytes(log_files) > SPILL_BYTES:
        spill = Spill()
        try:
            read: AuditLog | None = _read_spilled(log_files, decision_columns(columns), jobs, spill)
        except BaseException:
            spill.close()
            raise
    else:
        read = read_logs(logs, columns, jobs) if logs or not datasets else None
    named = [c for c, _, _ in decision_columns(columns)] if columns is not None else None
    plans: list[pl.LazyFrame] = []
    startups: list[pl.DataFrame] = []
    files: list[pl.Series] = []
    counts: dict[str, int] = {}
    if read is not None:
        plans.append(
            read.decisions.lazy().with_columns(day_expr())
            if spill is None
            else spill.scan(schema(CONTEXT + list(decision_columns(columns))))
        )
        startups.append(read.startups)
        files.append(pl.Series("file", [str(f) for f in read.files], pl.String))
        counts.update(read.counts)
    for root in datasets:
        scan = scan_dataset(root, named)
        plans.append(scan.decisions)
        startups.append(scan.startups)
        files.append(scan.file_names())
        counts["decision"] = counts.get("decision", 0) + scan.height()
        counts["navigator_startup"] = counts.get("navigator_startup", 0) + scan.startups.height
    return AuditScan(
        SourceFiles(pl.concat(files).unique()),
        pl.concat(plans, how="vertical"),
        pl.concat(startups, how="vertical", rechunk=True),
        read.issues if read is not None else [],
        counts,
        read.decisions if read is not None and not datasets and spill is None else None,
        spill,
    )


def _read_spilled(
    files: list[Path], decision: tuple[Column, ...], jobs: int | None, spill: Spill
) -> AuditLog:
    """`read_logs` of `files` with the decisions left in `spill`'s parts (an empty frame here)."""
    jobs = check_jobs(jobs)
    parts = [
        (unit, decision, spill.root, i) for i, unit in enumerate(units(files, jobs, BATCH_BYTES))
    ]
    got = _Gather(decision)
    done = ordered_map(_spill_unit, parts, jobs, steal=True)
    for s, i, c in track(done, "reading audit logs", total=len(parts),
                         records=lambda t: sum(t[2].values())):  # fmt: skip
        got.add(None, s, i, c)
    return got.log(files)
