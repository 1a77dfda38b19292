"""The reader's fast path: a clean file parsed by Arrow's JSON reader (pyarrow.json).

The reference path (`reader._read_slow`) parses line by line in Python and is the definition of
what the frames hold. This path gives the same frames for a file it accepts, several times
faster; for anything it is not sure about it returns None and the file goes the reference way:

- text checks first: a file that does not end in a newline, is not UTF-8, has a blank line, a
  carriage return, NaN or Infinity (Arrow accepts them in fields it skips, JSON does not) or
  an escaped UTF-16 surrogate;
- then Arrow with an explicit schema of the fields the frame columns read: a value of the wrong
  JSON type, a duplicated field, two objects on one line are errors, the file falls back, and
  there a wrong type becomes null exactly as documented in columns.py.

Only the lines whose parsed `_type` is another record type are parsed again with the startup
fields (each schema field costs time on every line); their bytes are found by a walk from
their file's start or end, not a search through the batch. tests/test_audit_fastpath.py
compares both paths on every fixture and on randomly mutated records.
"""

from __future__ import annotations

import bisect
import io
import itertools
from dataclasses import dataclass
from functools import cache
from typing import Any

import polars as pl
import pyarrow as pa
import pyarrow.json as pj

from sasctl.audit.columns import CONTEXT, DECISION, STARTUP, Column, schema
from sasctl.audit.lines import KNOWN_TYPES, Issue


def _safe_lines(blob: bytes) -> int | None:
    """The line count of text the Arrow reader reads as the reference path does, else None.

    (A blank line fails the every-line-opens-an-object test; a carriage return or two objects
    on one line change the row count and a lone surrogate is an Arrow error, caught after.)
    """
    if not blob.isascii():  # a word-at-a-time test: most logs need no decoding at all
        try:
            blob.decode("utf-8")  # Arrow does not check fields it skips
        except UnicodeDecodeError:
            return None
    lines = blob.count(b"\n")
    unsafe = (
        # Every line must open an object: a top-level `null` first row crashes pyarrow 26
        # (segfault), and any other non-object line is the reference path's to report.
        not blob.startswith(b"{")
        or blob.count(b"\n{") != lines - 1
        or b"NaN" in blob  # Arrow accepts NaN and Infinity in fields it skips; JSON does not
        or b"Infinity" in blob
    )
    return None if unsafe else lines


_OTHER = sorted(KNOWN_TYPES - {"decision"})
_ROW = "__line"
_STARTUP_AT = "__startup_line"
_SESSION = "__session"

_Tree = dict[str, Any]
# Context columns a decision takes from its governing startup: (column, startup field, type).
_GOVERNING = (
    ("schema_version", "audit_schema_version", pl.String),
    ("navigator_version", "version", pl.String),
    ("memory_digest_hash", "memory_digest_hash", pl.String),
    ("memory_status", "memory_status", pl.String),
    ("m3_preferences_count", "m3_preferences_count", pl.Int64),
)


def _insert(tree: _Tree, path: tuple[str | int, ...], dtype: Any) -> None:
    node = tree
    for i, step in enumerate(path):
        if not isinstance(step, str):
            raise TypeError(f"list index inside {path} is only supported as the last step")
        last = i == len(path) - 1
        nxt = None if last else path[i + 1]
        if isinstance(nxt, int):  # step is a list whose elements have this column's type
            leaf = pl.List(dtype)
            if node.setdefault(step, leaf) != leaf:
                raise TypeError(f"conflicting types for {path}")
            return
        if last:
            if node.setdefault(step, dtype) != dtype:
                raise TypeError(f"conflicting types for {path}")
            return
        child = node.setdefault(step, {})
        if not isinstance(child, dict):
            raise TypeError(f"{path} crosses a leaf")
        node = child


def _dtype(node: Any) -> Any:
    if isinstance(node, dict):
        return pl.Struct({k: _dtype(v) for k, v in node.items()})
    return node


@cache
def read_schema(decision: tuple[Column, ...], startup: bool = True) -> dict[str, Any]:
    """The strict polars schema of the fields the frame columns read (startups' too, or not)."""
    tree: _Tree = {"_type": pl.String, "session_id": pl.String}
    for _, dtype, path in (*decision, *(STARTUP if startup else ())):
        if path:
            _insert(tree, path, dtype)
    return {k: _dtype(v) for k, v in tree.items()}


def _expr(name: str, dtype: Any, path: tuple[str | int, ...]) -> pl.Expr:
    e = pl.col(str(path[0]))
    for step in path[1:]:
        e = e.list.get(step, null_on_oob=True) if isinstance(step, int) else e.struct.field(step)
    if isinstance(dtype, pl.List):
        e = e.list.drop_nulls()  # the reference path keeps only the strings (objects) of a list
    return e.cast(dtype).alias(name)


def _columns(columns: list[Column]) -> list[pl.Expr]:
    return [_expr(n, t, p) for n, t, p in columns if p]


def _arrow(dtype: Any) -> pa.DataType:
    if dtype == pl.String:
        return pa.string()
    if dtype == pl.Int64:
        return pa.int64()
    if dtype == pl.Float64:
        return pa.float64()
    if dtype == pl.Boolean:
        return pa.bool_()
    if isinstance(dtype, pl.List):
        return pa.list_(_arrow(dtype.inner))
    if isinstance(dtype, pl.Struct):
        return pa.struct([(f.name, _arrow(f.dtype)) for f in dtype.fields])
    raise TypeError(f"no Arrow type for {dtype}")


@cache
def _options(decision: tuple[Column, ...], startup: bool) -> pj.ParseOptions:
    schema_ = pa.schema([(k, _arrow(v)) for k, v in read_schema(decision, startup).items()])
    return pj.ParseOptions(explicit_schema=schema_, unexpected_field_behavior="ignore")


def _read(
    blob: bytes, numbers: pl.Series, decision: tuple[Column, ...], startup: bool
) -> pl.DataFrame:
    """Parse some lines of a file (strictly); `numbers` are their 1-based line numbers."""
    table = pj.read_json(
        io.BytesIO(blob),
        read_options=pj.ReadOptions(block_size=1 << 22),  # several blocks: threads can share
        parse_options=_options(decision, startup),
    )
    raw = pl.from_arrow(table)
    assert isinstance(raw, pl.DataFrame)
    if raw.height != numbers.len():  # two objects on one line, say: decline
        raise ValueError("line count mismatch")
    return raw.with_columns(numbers.alias(_ROW))


def _spans(blob: bytes, wanted: list[int], files: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """(start, end) byte offsets (end: the newline) of the `wanted` lines (1-based, ascending,
    numbered through the batch) in a batch of files given as (lines, bytes).

    Non-decision records are a file's first lines and its last, so each is found by a walk
    from the file's start (continuing from the previous wanted line of the same file) or, for
    a file's last line, from its end: no pass over the whole batch.
    """
    first = list(itertools.accumulate([1, *(n for n, _ in files[:-1])]))
    offset = list(itertools.accumulate([0, *(z for _, z in files[:-1])]))
    out: list[tuple[int, int]] = []
    # The walk: line `at_line` of file `at_file` starts at byte `at_pos`.
    at_file, at_line, at_pos = -1, 0, 0
    for number in wanted:
        f = bisect.bisect_right(first, number) - 1
        local, (lines, size), start = number - first[f] + 1, files[f], offset[f]
        if local == lines:  # a shutdown, say: found from the file's end
            end = start + size - 1
            cut = blob.rfind(b"\n", start, end)
            out.append((start if cut < 0 else cut + 1, end))
            continue
        if f != at_file or at_line > local:
            at_file, at_line, at_pos = f, 1, start
        while at_line < local:
            at_pos = blob.index(b"\n", at_pos) + 1
            at_line += 1
        out.append((at_pos, blob.index(b"\n", at_pos)))
    return out


def _parse(
    blob: bytes, decision: tuple[Column, ...], files: list[tuple[int, int]]
) -> pl.DataFrame | None:
    """All lines of a batch of files given as (lines, bytes), in order, with `_type` and their
    line numbers; None to decline.

    Startup fields cost the reader time on every line even where absent, so the batch is parsed
    with the decision fields only, and the few lines whose `_type` is another record type again
    with the startup fields too, replacing their rows.
    """
    n = sum(lines for lines, _ in files)
    try:
        rows = _read(blob, pl.int_range(1, n + 1, dtype=pl.Int64, eager=True), decision, False)
        numbers = rows.filter(pl.col("_type").is_in(_OTHER)).get_column(_ROW)
        parts = [rows.filter(~pl.col(_ROW).is_in(numbers.implode()))]
        if numbers.len():
            spans = _spans(blob, numbers.to_list(), files)
            other = b"".join(blob[b : e + 1] for b, e in spans)
            parts.append(_read(other, numbers, decision, True))
    except (pa.ArrowException, pl.exceptions.PolarsError, ValueError, UnicodeError):
        return None
    template = pl.DataFrame(schema=read_schema(decision)).with_columns(
        pl.lit(None, dtype=pl.Int64).alias(_ROW)
    )
    return pl.concat([template, *parts], how="diagonal").sort(_ROW)


@dataclass(frozen=True)
class FastFile:
    """One file's (or one batch of files') frames, issues and record counts."""

    decisions: pl.DataFrame
    startups: pl.DataFrame
    issues: list[Issue]
    counts: dict[str, int]


@dataclass(frozen=True, slots=True)
class Source:
    """One log handed to the fast path: its name, bytes, session group and file stem."""

    name: str
    blob: bytes
    group: str
    stem: str
    lines: int = -1  # its line count, when the caller has counted (`line_count`)


_FILE = "__file"


def line_count(blob: bytes) -> int | None:
    """The file's line count when the fast path may try it (the cheap text checks pass)."""
    if not blob or not blob.endswith(b"\n"):
        return None
    return _safe_lines(blob)


def clean(blob: bytes) -> bool:
    """True when the fast path may try this file (the cheap text checks pass)."""
    return line_count(blob) is not None


def read_fast(
    name: str, blob: bytes, group: str, stem: str, decision: tuple[Column, ...] = tuple(DECISION)
) -> FastFile | None:
    """Frames of one clean log, or None when the reference path must read it."""
    if not clean(blob):
        return None
    return read_fast_many([Source(name, blob, group, stem)], decision)


def read_fast_many(
    sources: list[Source], decision: tuple[Column, ...] = tuple(DECISION)
) -> FastFile | None:
    """Frames of several clean logs parsed as one (in order), or None to decline them all.

    Small files cost the reader a dozen frame operations each, whatever their size; one parse
    and one pass over a batch of files, with every per-file step (the governing startup, the
    session id) a window over the file, makes the cost per line instead. Every source must be
    `clean`. Line numbers, issues and frames are exactly those of reading each file alone.
    """
    lines = [src.lines if src.lines >= 0 else src.blob.count(b"\n") for src in sources]
    sizes = [len(src.blob) for src in sources]
    frame = _parse(
        b"".join(src.blob for src in sources), decision, list(zip(lines, sizes, strict=True))
    )
    if frame is None:
        return None
    starts = list(itertools.accumulate([0, *lines[:-1]]))
    meta = pl.DataFrame(
        {
            _FILE: pl.Series(range(len(sources)), dtype=pl.Int64),
            "__first": pl.Series(starts, dtype=pl.Int64),
            "__name": [src.name for src in sources],
            "__group": [src.group for src in sources],
            "__stem": [src.stem for src in sources],
        }
    )
    owner = pl.Series(_FILE, [i for i, n in enumerate(lines) for _ in range(n)], dtype=pl.Int64)
    sid = pl.col("session_id").cast(pl.String)
    frame = (
        frame.with_columns(owner)
        .join(meta, on=_FILE, how="left", maintain_order="left")
        .with_columns((pl.col(_ROW) - pl.col("__first")).alias("__local"))
        .with_columns(
            pl.when(pl.col("_type") == "navigator_startup")
            .then(pl.col(_ROW))
            .otherwise(None)
            .forward_fill()
            .over(_FILE)
            .alias(_STARTUP_AT),
            pl.when((pl.col("_type") == "session_start") & (sid.str.len_bytes() > 0))
            .then(sid)
            .otherwise(None)
            .forward_fill()
            .over(_FILE)
            .fill_null(pl.col("__stem"))
            .alias(_SESSION),
        )
    )
    issues: list[tuple[int, Issue]] = []
    counts: dict[str, int] = {}
    unknown = frame.filter(~pl.col("_type").is_in(sorted(KNOWN_TYPES)) | pl.col("_type").is_null())
    for f, name, line, k in unknown.select(_FILE, "__name", "__local", "_type").iter_rows():
        issues.append(
            (f, Issue(name, line, "unknown_type", f"unknown record type {k!r} skipped", False))
        )
    for k, c in frame.group_by("_type").len().drop_nulls().iter_rows():
        if k in KNOWN_TYPES:
            counts[k] = c
    startups_raw = frame.filter(pl.col("_type") == "navigator_startup")
    startups = startups_raw.select(
        pl.col("__name").alias("file"),
        pl.col("__local").alias("line"),
        pl.col("__group").alias("session_group"),
        pl.col(_SESSION).alias("session_id"),
        *_columns(STARTUP),
    ).cast(schema(STARTUP))  # type: ignore[arg-type]
    # The governing startup's fields, under names no record field can clash with.
    governing = startups_raw.select(
        pl.col(_ROW).alias(_STARTUP_AT),
        *(pl.col(src).cast(dtype).alias(f"__g_{ctx}") for ctx, src, dtype in _GOVERNING),
    )
    dec = frame.filter(pl.col("_type") == "decision")
    orphans = dec.filter(pl.col(_STARTUP_AT).is_null())
    for f, name, line in orphans.select(_FILE, "__name", "__local").iter_rows():
        issues.append(
            (
                f,
                Issue(
                    name,
                    line,
                    "decision_before_startup",
                    "decision before any navigator_startup record",
                    False,
                ),
            )
        )
    decisions = (
        dec.join(governing, on=_STARTUP_AT, how="left", maintain_order="left")
        .select(
            pl.col("__name").alias("file"),
            pl.col("__local").alias("line"),
            pl.col("__group").alias("session_group"),
            pl.col(_SESSION).alias("session_id"),
            *(pl.col(f"__g_{ctx}").alias(ctx) for ctx, _, _ in _GOVERNING),
            *_columns(list(decision)),
        )
        .cast(schema(CONTEXT + list(decision)))  # type: ignore[arg-type]
    )
    issues.sort(key=lambda fi: (fi[0], fi[1].line or 0))
    return FastFile(decisions, startups, [i for _, i in issues], counts)
