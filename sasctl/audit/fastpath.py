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

Only the lines naming a non-decision record type are parsed with the startup fields (each
schema field costs time on every line). tests/test_audit_fastpath.py compares both paths on
every fixture and on randomly mutated records.
"""

from __future__ import annotations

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


def _unsafe(blob: bytes) -> bool:
    """Text the Arrow reader would read differently from the reference path (cheap checks).

    (A blank line fails the every-line-opens-an-object test; a carriage return or two objects
    on one line change the row count and a lone surrogate is an Arrow error, caught after.)
    """
    try:
        blob.decode("utf-8")  # Arrow does not check fields it skips
    except UnicodeDecodeError:
        return True
    lines = blob.count(b"\n")
    return (
        # Every line must open an object: a top-level `null` first row crashes pyarrow 26
        # (segfault), and any other non-object line is the reference path's to report.
        not blob.startswith(b"{")
        or blob.count(b"\n{") != lines - 1
        or b"NaN" in blob  # Arrow accepts NaN and Infinity in fields it skips; JSON does not
        or b"Infinity" in blob
    )


# Byte strings that every non-decision record type's name contains ("session_start",
# "navigator_startup", "shutdown"): two scans instead of three; a false hit is harmless.
_OTHER_TYPES = (b"_start", b"shutdown")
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


def _other_lines(blob: bytes) -> list[tuple[int, int, int]]:
    """(line number, start, end) of every line naming a non-decision record type."""
    spans: dict[int, int] = {}
    for name in _OTHER_TYPES:
        pos = blob.find(name)
        while pos != -1:
            begin = blob.rfind(b"\n", 0, pos) + 1
            end = blob.find(b"\n", pos)
            spans[begin] = end
            pos = blob.find(name, end)
    out: list[tuple[int, int, int]] = []
    line, prev = 1, 0
    for begin in sorted(spans):
        line += blob.count(b"\n", prev, begin)
        prev = begin
        out.append((line, begin, spans[begin]))
    return out


def _parse(blob: bytes, decision: tuple[Column, ...], n: int) -> pl.DataFrame | None:
    """All `n` lines, in order, with `_type` and their line numbers; None to decline.

    Startup fields cost the reader time on every line even where absent, so the file is parsed
    with the decision fields only, and the few lines that name another record type (found by a
    byte search) again with the startup fields too, replacing their rows. Every other line must
    then be a decision (or of an unknown type).
    """
    others = _other_lines(blob)
    numbers = pl.Series(_ROW, [no for no, _, _ in others], dtype=pl.Int64)
    try:
        rows = _read(blob, pl.int_range(1, n + 1, dtype=pl.Int64, eager=True), decision, False)
        rest = rows.filter(~pl.col(_ROW).is_in(numbers.implode()))
        if not rest.filter(pl.col("_type").is_in(sorted(KNOWN_TYPES - {"decision"}))).is_empty():
            return None  # a record type written in a way the byte search missed (escaped)
        parts = [rest]
        if others:
            other = b"".join(blob[b : e + 1] for _, b, e in others)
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


_FILE = "__file"


def clean(blob: bytes) -> bool:
    """True when the fast path may try this file (the cheap text checks pass)."""
    return bool(blob) and blob.endswith(b"\n") and not _unsafe(blob)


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
    lines = [src.blob.count(b"\n") for src in sources]
    frame = _parse(b"".join(src.blob for src in sources), decision, sum(lines))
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
