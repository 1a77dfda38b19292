"""The reader's fast path: a clean file parsed by polars' native NDJSON reader.

The reference path (`reader._read_slow`) parses line by line in Python and is the definition of
what the frames hold. This path gives the same frames for a file it accepts, 10-30x faster;
for anything it is not sure about it returns None and the file goes the reference way:

- text checks first: a file that is empty, does not end in a newline, has a blank line, a
  carriage return, an escaped UTF-16 surrogate (polars accepts lone ones, orjson does not) or
  an integer of 19 or more digits (polars reads one beyond 64 bits into a string column);
- then polars with a *strict* schema: strings are read as Categorical and numbers as exact
  types, so a wrong JSON type is an error (polars would otherwise turn 5 into "5") and the
  file falls back, where a wrong type becomes null exactly as documented in columns.py.

One known difference: for a duplicated key in one JSON object polars keeps the first value,
orjson the last. Tests (tests/test_audit_fastpath.py) compare both paths on every fixture.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass
from functools import cache
from typing import Any

import polars as pl

from sasctl.audit.columns import CONTEXT, DECISION, STARTUP, Column, schema
from sasctl.audit.lines import KNOWN_TYPES, Issue

_UNSAFE = re.compile(
    rb"(?:^|\n)[ \t\f\v]*\n"  # a blank line
    rb"|\r"
    rb"|\\u[dD][89a-fA-F]"  # an escaped UTF-16 surrogate
    rb"|(?<![.\d])\d{19,}"  # an integer beyond 64 bits: polars would stringify it as a category
)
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


def _strict(dtype: Any) -> Any:
    if dtype == pl.String:
        return pl.Categorical
    if isinstance(dtype, pl.List):
        return pl.List(_strict(dtype.inner))
    if isinstance(dtype, pl.Struct):
        return pl.Struct({f.name: _strict(f.dtype) for f in dtype.fields})
    return dtype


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
    return _strict(node)


@cache
def read_schema(decision: tuple[Column, ...]) -> dict[str, Any]:
    """The strict polars schema of every field the frame columns read, for all record types."""
    tree: _Tree = {"_type": pl.String, "session_id": pl.String}
    for _, dtype, path in (*decision, *STARTUP):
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


@dataclass(frozen=True)
class FastFile:
    """One file's frames, issues and record counts."""

    decisions: pl.DataFrame
    startups: pl.DataFrame
    issues: list[Issue]
    counts: dict[str, int]


def read_fast(
    name: str, blob: bytes, group: str, stem: str, decision: tuple[Column, ...] = tuple(DECISION)
) -> FastFile | None:
    """Frames of one clean log, or None when the reference path must read it."""
    if not blob.endswith(b"\n") or not blob.strip() or _UNSAFE.search(blob):
        return None
    try:
        raw = pl.read_ndjson(io.BytesIO(blob), schema=read_schema(decision))
    except (pl.exceptions.PolarsError, OverflowError, ValueError):
        return None
    n_lines = blob.count(b"\n")
    if raw.height != n_lines:  # never seen; if polars ever split lines differently, be safe
        return None
    kind = pl.col("_type").cast(pl.String)
    sid = pl.col("session_id").cast(pl.String)
    frame = raw.with_columns(
        pl.int_range(1, pl.len() + 1, dtype=pl.Int64).alias(_ROW),
        kind.alias("_type"),
    ).with_columns(
        pl.when(pl.col("_type") == "navigator_startup")
        .then(pl.col(_ROW))
        .otherwise(None)
        .forward_fill()
        .alias(_STARTUP_AT),
        pl.when((pl.col("_type") == "session_start") & (sid.str.len_bytes() > 0))
        .then(sid)
        .otherwise(None)
        .forward_fill()
        .fill_null(stem)
        .alias(_SESSION),
    )
    issues: list[Issue] = []
    counts: dict[str, int] = {}
    unknown = frame.filter(~pl.col("_type").is_in(sorted(KNOWN_TYPES)) | pl.col("_type").is_null())
    for line, k in unknown.select(_ROW, "_type").iter_rows():
        issues.append(
            Issue(name, line, "unknown_type", f"unknown record type {k!r} skipped", False)
        )
    for k, c in frame.group_by("_type").len().drop_nulls().iter_rows():
        if k in KNOWN_TYPES:
            counts[k] = c
    startups_raw = frame.filter(pl.col("_type") == "navigator_startup")
    startups = startups_raw.select(
        pl.lit(name).alias("file"),
        pl.col(_ROW).alias("line"),
        pl.lit(group).alias("session_group"),
        pl.col(_SESSION).alias("session_id"),
        *_columns(STARTUP),
    ).cast(schema(STARTUP))  # type: ignore[arg-type]
    # The governing startup's fields, under names no record field can clash with.
    governing = startups_raw.select(
        pl.col(_ROW).alias(_STARTUP_AT),
        *(pl.col(src).cast(dtype).alias(f"__g_{ctx}") for ctx, src, dtype in _GOVERNING),
    )
    dec = frame.filter(pl.col("_type") == "decision")
    for (line,) in dec.filter(pl.col(_STARTUP_AT).is_null()).select(_ROW).iter_rows():
        issues.append(
            Issue(
                name,
                line,
                "decision_before_startup",
                "decision before any navigator_startup record",
                False,
            )
        )
    decisions = (
        dec.join(governing, on=_STARTUP_AT, how="left", maintain_order="left")
        .select(
            pl.lit(name).alias("file"),
            pl.col(_ROW).alias("line"),
            pl.lit(group).alias("session_group"),
            pl.col(_SESSION).alias("session_id"),
            *(pl.col(f"__g_{ctx}").alias(ctx) for ctx, _, _ in _GOVERNING),
            *_columns(list(decision)),
        )
        .cast(schema(CONTEXT + list(decision)))  # type: ignore[arg-type]
    )
    issues.sort(key=lambda i: i.line or 0)
    return FastFile(decisions, startups, issues, counts)
