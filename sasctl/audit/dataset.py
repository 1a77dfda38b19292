"""The decision and startup frames as a Hive-partitioned parquet dataset, and back.

`sasctl export LOGS --out DATASET` writes

    DATASET/_sasctl_dataset.json
    DATASET/decisions/platform_id=<id>/date=<YYYY-MM-DD>/part-<key>.parquet
    DATASET/startups/platform_id=<id>/date=<YYYY-MM-DD>/part-<key>.parquet

with the reader's documented columns (`audit/columns.py`), `timestamp` as logged (float
seconds, so nothing is lost), `time` beside it as timestamp[us, UTC] for the engines, and the
partition keys in the path only (Hive's convention, which DuckDB, Spark, Trino and
polars read). `<key>` names the source log (its file name and session id), so exporting a log
again rewrites its own parts, with the records it holds now, and never duplicates a row:
export is appendable and idempotent per log file. `read_dataset` is the inverse that
`read_logs` uses when it is handed a dataset directory: a polars lazy scan that reads only the
columns asked for.
"""

from __future__ import annotations

import hashlib
import io
import math
from collections.abc import Collection, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote

import orjson
import polars as pl

from sasctl.audit.columns import CONTEXT, DECISION, STARTUP, schema
from sasctl.audit.lines import Issue
from sasctl.errors import DatasetError, UsageError, located, opt
from sasctl.fileio import write_atomic

MARKER = "_sasctl_dataset.json"
FORMAT = {"format": "sasctl audit dataset", "version": 1, "partitioning": ["platform_id", "date"]}
TABLES = ("decisions", "startups")
NULL_PARTITION = "__HIVE_DEFAULT_PARTITION__"  # Hive's name for a null partition value
TIME = pl.Datetime("us", "UTC")


def is_dataset(path: Path) -> bool:
    """A directory `sasctl export` wrote (it holds the marker file)."""
    return (path / MARKER).is_file()


@dataclass
class ExportResult:
    """What one export did."""

    out: Path
    logs: int = 0
    rows: dict[str, int] = field(default_factory=lambda: dict.fromkeys(TABLES, 0))
    written: list[Path] = field(default_factory=list)
    unchanged: list[Path] = field(default_factory=list)
    issues: list[Issue] = field(default_factory=list)


def part_key(log: Path, session_id: str | None) -> str:
    """The name a log's parts carry: stable across exports, whatever the path it is read by."""
    return hashlib.sha256(f"{log.name}\0{session_id or ''}".encode()).hexdigest()[:16]


def _partition(value: object) -> str:
    return NULL_PARTITION if value is None else quote(str(value), safe="")


def epoch_us(t: float | None) -> int | None:
    """Seconds -> whole microseconds, rounded as `datetime.fromtimestamp` rounds them."""
    if t is None:
        return None
    frac, whole = math.modf(t)
    return int(whole) * 1_000_000 + round(frac * 1e6)


def epoch_us_expr(col: str, name: str | None = None) -> pl.Expr:
    """`epoch_us` of a column of float seconds, as timestamp[us, UTC]."""
    whole = pl.col(col).floor()
    frac_us = ((pl.col(col) - whole) * 1e6).round().cast(pl.Int64)
    return (whole.cast(pl.Int64) * 1_000_000 + frac_us).cast(TIME).alias(name or col)


def _to_dataset(frame: pl.DataFrame) -> pl.DataFrame:
    return frame.with_columns(epoch_us_expr("timestamp", "time")).with_columns(
        date=pl.col("time").dt.strftime("%Y-%m-%d")
    )


def _parquet_bytes(frame: pl.DataFrame) -> bytes:
    buf = io.BytesIO()
    frame.write_parquet(buf, compression="zstd", statistics=True)
    return buf.getvalue()


def _write_parts(
    out: Path, table: str, frame: pl.DataFrame, key: str, result: ExportResult
) -> None:
    if frame.is_empty():
        return
    data = _to_dataset(frame)
    groups = data.partition_by(["platform_id", "date"], as_dict=True, maintain_order=True)
    for (platform, date), part in sorted(groups.items(), key=lambda kv: tuple(map(str, kv[0]))):
        where = out / table / f"platform_id={_partition(platform)}" / f"date={_partition(date)}"
        path = where / f"part-{key}.parquet"
        blob = _parquet_bytes(part.drop("platform_id", "date"))
        if path.is_file() and path.read_bytes() == blob:
            result.unchanged.append(path)
            continue
        where.mkdir(parents=True, exist_ok=True)
        write_atomic(path, blob)
        result.written.append(path)
    result.rows[table] += frame.height


def export_logs(paths: Iterable[str | Path], out: Path) -> ExportResult:
    """Add (or refresh) every audit log under `paths` in the dataset at `out`."""
    from sasctl.audit.discover import discover
    from sasctl.audit.reader import read_logs

    if out.exists() and not out.is_dir():
        raise UsageError(f"{opt('out')} {out}: exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not is_dataset(out):
        raise UsageError(
            f"{opt('out')} {out}: not an export dataset (no {MARKER}); choose a new one"
        )
    result = ExportResult(out)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / MARKER, orjson.dumps(FORMAT, option=orjson.OPT_SORT_KEYS) + b"\n")
    for log in discover(paths):
        read = read_logs([log])
        result.issues += read.issues
        result.logs += 1
        sessions = read.decisions["session_id"].drop_nulls().unique().sort().to_list()
        if not sessions:
            sessions = read.startups["session_id"].drop_nulls().unique().sort().to_list()
        key = part_key(log, sessions[0] if sessions else None)
        _write_parts(out, "decisions", read.decisions, key, result)
        _write_parts(out, "startups", read.startups, key, result)
    return result


def _scan(root: Path, table: str, wanted: list[tuple[str, pl.DataType]]) -> pl.DataFrame:
    files = sorted((root / table).glob("platform_id=*/date=*/*.parquet"))
    if not files:
        return pl.DataFrame(schema=dict(wanted))
    try:
        lf = pl.scan_parquet(
            files,
            hive_partitioning=True,
            hive_schema={"platform_id": pl.String, "date": pl.String},
            missing_columns="insert",
            extra_columns="ignore",
        )
        have = lf.collect_schema()
        cols = [
            pl.col(n).cast(t) if n in have else pl.lit(None, dtype=t).alias(n) for n, t in wanted
        ]
        return lf.select(cols).sort(["file", "line"], nulls_last=True).collect()
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DatasetError(
            located(root / table, f"unreadable dataset ({exc})".replace("\n", " "))
        ) from None


def read_dataset(
    root: Path, decision_columns: Collection[str] | None = None
) -> tuple[pl.DataFrame, pl.DataFrame, list[Path]]:
    """(decision frame, startup frame, source log files) of an exported dataset."""
    wanted = [
        (n, t)
        for n, t in schema(CONTEXT + list(DECISION)).items()
        if decision_columns is None or n in decision_columns or n in dict(schema(CONTEXT))
    ]
    decisions = _scan(root, "decisions", wanted)
    startups = _scan(root, "startups", list(schema(STARTUP).items()))
    files = sorted({Path(f) for f in decisions["file"].drop_nulls().to_list()})
    return decisions, startups, files
