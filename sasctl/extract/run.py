"""The extraction orchestrator: logs -> decision frame -> M1..M5 -> files."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import polars as pl

from sasctl.audit import AuditLog, AuditScan, scan_logs
from sasctl.audit.dataset import DAY
from sasctl.audit.timeline import mark
from sasctl.env import Environment
from sasctl.errors import ReaderError
from sasctl.extract.files import MemoryFormat
from sasctl.extract.frame import USED, Frame, prepare
from sasctl.extract.lazy import LazyTasks
from sasctl.extract.m1 import extract_m1
from sasctl.extract.m2 import extract_m2
from sasctl.extract.m3 import extract_m3
from sasctl.extract.m4 import extract_m4
from sasctl.extract.m5 import extract_m5, in_time_order
from sasctl.extract.model import ExtractOptions, Memory
from sasctl.extract.write import PendingM5, write_memory


@dataclass(frozen=True)
class ExtractResult:
    """What `sasctl extract` did."""

    out_dir: Path
    files: list[Path]
    removed: list[Path]
    logs: int
    decisions: int
    counts: dict[str, int]
    warnings: tuple[str, ...] = field(default=())
    map_note: str = ""  # which POI map M1 was built from


def map_check(log: AuditLog | AuditScan, env: Environment, bundled: bool) -> tuple[str, str | None]:
    """(which map M1 comes from, a warning when the logs say they used another one).

    2.1 startups carry the MD5 of the POI file the robot ran with (`geojson_md5`); session E's
    is the v2 file, where `fire_hydrant_cb202` became `fire_extinguisher_cb202`.
    """
    ours = env.md5()["geojson_md5"]
    name = "the bundled FIIR map" if bundled else str(env.files.pois)
    note = f"M1 from {name} (POIs md5 {ours[:8]})"
    recorded = log.startups["geojson_md5"].drop_nulls().unique().sort().to_list()
    other = [m for m in recorded if m != ours]
    if not other:
        return note, None
    n = log.startups.filter(log.startups["geojson_md5"].is_in(other)).height
    return note, (
        f"{n} start(s) of these logs ran with POI file md5 {', '.join(m[:8] for m in other)}, "
        f"not {name} ({ours[:8]}): pass --env DIR with the map they were recorded with"
    )


def extract_memory(log: AuditLog, env: Environment, options: ExtractOptions) -> Memory:
    """Compute the five memory categories from an AuditLog (snapshot rebuild, no I/O)."""
    return _memory(log.decisions, log.startups, env, options)


def _memory(
    decisions: Frame,
    startups: pl.DataFrame,
    env: Environment,
    options: ExtractOptions,
    pending: PendingM5 | None = None,
) -> Memory:
    """M1..M4 as aggregations of the decisions; M5 materialised only for an in-memory frame
    (`pending`: by that writer, M5 of `decisions`, meanwhile)."""
    d = prepare(decisions)
    m4, warnings = extract_m4(startups, env, options.platforms)
    mark("M4 done")
    dated = d  # M2's evidence and M5 go day by day on a dataset's `date` partitions
    m5: Callable[[], pl.DataFrame | LazyTasks]
    if isinstance(decisions, pl.LazyFrame):
        dated = prepare(decisions, keep=(DAY,))
        m5 = partial(LazyTasks, dated)
    else:
        m5 = partial(tasks_of, decisions) if pending is None else pending.rows
    m1 = extract_m1(d, env, by_platform=options.platforms is not None)
    mark("M1 done")
    m2 = extract_m2(dated)
    mark("M2 done")
    m3 = extract_m3(d, options.promotion)
    mark("M3 done")
    return Memory(m1=m1, m2=m2, m3=m3, m4=m4, m5=m5(), warnings=tuple(warnings))


def tasks_of(decisions: pl.DataFrame) -> pl.DataFrame:
    """M5 of an in-memory decision frame: its rows in time order."""
    return in_time_order(extract_m5(prepare(decisions)))


def require_readable(log: AuditLog | AuditScan, out_dir: Path) -> None:
    """Refuse to rebuild memory from inputs none of which could be read.

    Extraction is a snapshot rebuild: the output replaces what `out_dir` held. When every log
    was unreadable (permissions, not UTF-8, not JSON) the "snapshot" would be empty, and writing
    it would destroy the memory that was there for no reason but a bad input.
    """
    if log.counts or not log.files:
        return
    errors = [i for i in log.issues if i.error]
    if not errors:
        return  # readable logs that simply hold no records: an empty snapshot is the truth
    raise ReaderError(
        f"none of the {len(log.files)} input log(s) could be read (first: {errors[0]}); "
        f"{out_dir} left unchanged"
    )


def run_extract(
    paths: Iterable[str | Path],
    out_dir: Path,
    env: Environment,
    options: ExtractOptions,
    fmt: MemoryFormat = MemoryFormat.jsonl,
    bundled: bool = False,
    jobs: int | None = 1,
) -> ExtractResult:
    """Read the logs under `paths`, extract M1..M5 and write them to `out_dir`.

    `bundled` says `env` is the default map (for the note saying where M1 comes from); `jobs`
    processes read the logs (None: one per core; the memory is the same for any number)."""
    mark("extract start")
    log = scan_logs(paths, columns=USED, jobs=jobs)
    mark("read done")
    pending: PendingM5 | None = None
    try:
        require_readable(log, out_dir)
        decisions = log.decisions if log.in_memory is None else log.in_memory
        if log.in_memory is not None:  # M5 sorted and written beside M1..M4 (see PendingM5)
            frame = log.in_memory
            pending = PendingM5(out_dir, fmt, lambda: tasks_of(frame))
        memory = _memory(decisions, log.startups, env, options, pending)
        files, removed = write_memory(memory, out_dir, fmt, pending)
        mark("written")
        counts = memory.counts()
        mark("counted")
    finally:
        if pending is not None:
            pending.abort()  # nothing replaced if anything above failed; a no-op once committed
        log.close()  # the memory is written and counted (lazily, from spilled parts) by now
    skipped = [str(i) for i in log.issues if i.error]
    note, mismatch = map_check(log, env, bundled)
    warnings = memory.warnings + tuple(f"skipped: {s}" for s in skipped)
    warnings += (mismatch,) if mismatch else ()
    return ExtractResult(
        out_dir,
        files,
        removed,
        len(log.files),
        counts["M5"],
        counts,
        warnings,
        note,
    )
