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
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import overload
from urllib.parse import quote

import orjson
import polars as pl

from sasctl.audit.columns import CONTEXT, DECISION, STARTUP, schema
from sasctl.audit.lines import Issue
from sasctl.errors import DatasetError, UsageError, first_line, located, opt
from sasctl.fileio import write_atomic

MARKER = "_sasctl_dataset.json"
FORMAT = {"format": "sasctl audit dataset", "version": 1, "partitioning": ["platform_id", "date"]}
TABLES = ("decisions", "startups")
NULL_PARTITION = "__HIVE_DEFAULT_PARTITION__"  # Hive's name for a null partition value
TIME = pl.Datetime("us", "UTC")
DAY = "date"  # the partition column that is not a frame column
PARTITIONS = ("platform_id", DAY)


def is_dataset(path: Path) -> bool:
    """A directory `sasctl export` wrote (it holds the marker file); a look-alike is refused."""
    if (path / MARKER).is_file():
        return True
    if any(next((path / t).glob("platform_id=*"), None) is not None for t in TABLES):
        raise UsageError(
            f"{path}: has {'/'.join(TABLES)} folders but no {MARKER}: not a dataset sasctl "
            f"export wrote (export the logs with `sasctl export LOGS --out DIR`)"
        )
    return False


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
    return frame.with_columns(epoch_us_expr("timestamp", "time"), day_expr())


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


def day_expr(timestamp: str = "timestamp") -> pl.Expr:
    """The `date` partition of a row: its UTC day (null without a time), as export writes it."""
    return epoch_us_expr(timestamp, "_t").dt.strftime("%Y-%m-%d").alias(DAY)


def check_dataset(root: Path) -> None:
    """Refuse a marker that is not this format's (another tool's, or a newer version)."""
    marker = root / MARKER
    try:
        doc = orjson.loads(marker.read_bytes())
    except (OSError, orjson.JSONDecodeError) as exc:
        raise DatasetError(located(marker, f"not a sasctl dataset marker ({exc})")) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT["format"]:
        raise DatasetError(located(marker, f"not a {FORMAT['format']!r} marker", field="format"))
    if doc.get("version") != FORMAT["version"]:
        raise DatasetError(
            located(
                marker,
                f"version {doc.get('version')!r}; this sasctl reads version {FORMAT['version']}",
                field="version",
            )
        )


def _parts(root: Path, table: str) -> list[Path]:
    return sorted((root / table).glob("platform_id=*/date=*/*.parquet"))


# Decision columns added after datasets of this format version were first written (schema
# 2.2's record of the semantic step's match and of a semantic-cascade rewrite): a part exported
# before lacks them, and they read as null there, as the JSONL reader gives null for a log
# without the field.
LATER_COLUMNS = frozenset(
    {
        "affordances_md5",
        "semantic_margin",
        "semantic_margin_required",
        "semantic_model_id",
        "semantic_rewrite_rules",
        "semantic_rewrite_text",
        "semantic_runner_up",
        "semantic_score",
        "semantic_target",
        "semantic_threshold",
    }
)


def _check_part(path: Path, wanted: dict[str, pl.DataType]) -> bool:
    """Every wanted column present with the type export writes (checked from the footer);
    False when the part lacks one of the LATER_COLUMNS (then it reads as null)."""
    complete = True
    try:
        have = pl.read_parquet_schema(path)
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DatasetError(
            located(path, f"not a readable parquet file ({first_line(exc)})")
        ) from None
    for name, dtype in wanted.items():
        if name in PARTITIONS:
            continue  # in the path, not the file
        if name not in have and name in LATER_COLUMNS:
            complete = False
        elif name not in have:
            raise DatasetError(
                located(path, "column missing; re-export the logs (sasctl export)", field=name)
            )
        elif have[name] != dtype:
            raise DatasetError(located(path, f"{have[name]} values, expected {dtype}", field=name))
    return complete


def scan_table(root: Path, table: str, wanted: list[tuple[str, pl.DataType]]) -> pl.LazyFrame:
    """One table of a dataset as a lazy scan of the wanted columns plus `date` (its partition).

    Each part's footer is checked first (column names and types), so a bad part is one line
    naming the file and column, not a polars error from the middle of a query.
    """
    files = _parts(root, table)
    schema_ = dict(wanted)
    if not files:
        return pl.LazyFrame(schema={**schema_, DAY: pl.String})
    complete = [_check_part(f, schema_) for f in files]
    if all(complete):
        return pl.scan_parquet(
            files,
            hive_partitioning=True,
            hive_schema={"platform_id": pl.String, DAY: pl.String},
            extra_columns="ignore",
        ).select(*schema_, DAY)
    # Older parts: the columns they lack are inserted as typed nulls.
    in_files = {n: t for n, t in schema_.items() if n not in PARTITIONS}
    return pl.scan_parquet(
        files,
        schema=in_files,
        hive_partitioning=True,
        hive_schema={"platform_id": pl.String, DAY: pl.String},
        missing_columns="insert",
        extra_columns="ignore",
    ).select(*schema_, DAY)


def _collect(root: Path, table: str, plan: pl.LazyFrame) -> pl.DataFrame:
    try:
        return plan.sort(["file", "line"], nulls_last=True).drop(DAY).collect(engine="streaming")
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DatasetError(
            located(root / table, f"unreadable dataset ({first_line(exc)})")
        ) from None


def decision_schema(decision_columns: Collection[str] | None) -> list[tuple[str, pl.DataType]]:
    """The context columns and the decision columns named (all when None), typed."""
    return [
        (n, t)
        for n, t in schema(CONTEXT + list(DECISION)).items()
        if decision_columns is None or n in decision_columns or n in dict(schema(CONTEXT))
    ]


class SourceFiles(Sequence[Path]):
    """Source log file names as a sequence of paths, held as one string column.

    A fleet's dataset can name a million logs; `extract` needs their count, and a list of that
    many `Path` objects is most of a gigabyte. The names are sorted once, when first indexed.
    """

    def __init__(self, names: pl.Series) -> None:
        self._names = names
        self._sorted = False

    def __len__(self) -> int:
        return self._names.len()

    @overload
    def __getitem__(self, i: int) -> Path: ...
    @overload
    def __getitem__(self, i: slice) -> list[Path]: ...
    def __getitem__(self, i: int | slice) -> Path | list[Path]:
        if not self._sorted:
            self._names, self._sorted = self._names.sort(), True
        if isinstance(i, slice):
            return [Path(n) for n in self._names[i].to_list()]
        return Path(self._names[i])


@dataclass(frozen=True)
class DatasetScan:
    """An exported dataset, lazily: decisions never collected, startups (one per log) read."""

    root: Path
    decisions: pl.LazyFrame  # with `date`, the partition column, for day-by-day work
    startups: pl.DataFrame

    def file_names(self) -> pl.Series:
        """The dataset's source logs, one distinct name each: `log_keys` (see there)."""
        return log_keys(self.root)

    def height(self) -> int:
        """Decisions in the dataset (from the parquet footers)."""
        return int(self.decisions.select(pl.len()).collect(engine="streaming").item())


KEY_BATCH = 65_536
LOGS_KEY = "sasctl.logs"  # a part's footer metadata: the keys of the logs it holds (JSON list)


def _part_logs(part: Path) -> list[str]:
    """The keys of the logs a part holds: its footer's `sasctl.logs` list (a part holding several
    logs, e.g. compacted), else the one log whose key export put in its name (`part-<key>`)."""
    try:
        listed = pl.read_parquet_metadata(part).get(LOGS_KEY)
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise DatasetError(
            located(part, f"not a readable parquet file ({first_line(exc)})")
        ) from None
    if listed is None:
        return [part.stem.removeprefix("part-")]
    try:
        keys = orjson.loads(listed)
    except orjson.JSONDecodeError:
        keys = None
    if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys):
        raise DatasetError(located(part, "expected a JSON list of log keys", field=LOGS_KEY))
    return keys


def log_keys(root: Path) -> pl.Series:
    """One name per source log of the dataset: the key its parts carry (distinct, sorted).

    Read from the parts' names and footers, never from the rows: counting logs by the distinct
    `file` of every decision held every name (about 0.3 GB per million logs while they were
    made unique). A log split over days and platforms has one key in all its parts, and a log
    with startups but no decision is counted too, as reading the JSONL counts it.
    """
    found = pl.Series("file", [], pl.String)
    batch: list[str] = []
    for table in TABLES:
        for part in _parts(root, table):
            batch += _part_logs(part)
            if len(batch) >= KEY_BATCH:  # as a column, not as Python strings
                found = pl.concat([found, pl.Series("file", batch, pl.String)]).unique()
                batch = []
    return pl.concat([found, pl.Series("file", batch, pl.String)]).unique().sort()


def scan_dataset(root: Path, decision_columns: Collection[str] | None = None) -> DatasetScan:
    """A dataset `sasctl export` wrote, checked, with the decision table as a lazy scan."""
    check_dataset(root)
    decisions = scan_table(root, "decisions", decision_schema(decision_columns))
    startups = _collect(
        root, "startups", scan_table(root, "startups", list(schema(STARTUP).items()))
    )
    return DatasetScan(root, decisions, startups)


def read_dataset(
    root: Path, decision_columns: Collection[str] | None = None
) -> tuple[pl.DataFrame, pl.DataFrame, list[Path]]:
    """(decision frame, startup frame, source log files) of an exported dataset, in memory."""
    scan = scan_dataset(root, decision_columns)
    decisions = _collect(root, "decisions", scan.decisions)
    files = sorted({Path(f) for f in decisions["file"].drop_nulls().to_list()})
    return decisions, scan.startups, files
