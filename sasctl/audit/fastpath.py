"""The reader's fast path: clean files decoded by msgspec into structs of only the used fields.

The reference path (`reader._read_slow`) parses line by line in Python (orjson) and is the
definition of what the frames hold. This path gives the same frames for the files it accepts,
several times faster; for anything it is not sure about it returns None and the files go the
reference way. msgspec decodes each line into a typed struct of the fields the frame columns
read, skipping the rest without building it, and is stricter than the reference wherever they
differ, so a line it decodes is one orjson reads to the same values:

- a value of the wrong JSON type (which the reference nulls), a non-object or blank line, two
  objects on one line, NaN, a lone UTF-16 surrogate, nesting deeper than orjson allows, an
  integer outside Int64 in a read field: errors, and the files fall back;
- what msgspec does not check in the fields it skips is checked on the text first (`clean`):
  the file ends in a newline, is UTF-8, and holds no number that overflows a double (orjson
  rejects `1e400`; a candidate, a 3-digit exponent or a long run of digits, is rare and its
  line is parsed by orjson to decide).

Only `navigator_startup` lines are decoded again with the startup fields (each field costs
time on every line). tests/test_audit_fastpath.py compares both paths on every fixture, on
randomly mutated records and on byte-level edge cases.
"""

from __future__ import annotations

import itertools
import keyword
import operator
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import msgspec
import orjson
import polars as pl
import pyarrow as pa

from sasctl.audit.arrowio import ArrowArray
from sasctl.audit.columns import CONTEXT, DECISION, STARTUP, Column, schema
from sasctl.audit.lines import KNOWN_TYPES, Issue
from sasctl.audit.numbers import may_overflow
from sasctl.env.load import gc_paused

astuple = msgspec.structs.astuple

_ROW = "__line"
_STARTUP_AT = "__startup_line"
_SESSION = "__session"
_STARTUP_TYPE = "navigator_startup"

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


@cache
def _tree(decision: tuple[Column, ...], startup: bool) -> _Tree:
    """The fields the frame columns read, as nested dicts of their polars types."""
    tree: _Tree = {"_type": pl.String, "session_id": pl.String}
    for _, dtype, path in (*decision, *(STARTUP if startup else ())):
        if path:
            _insert(tree, path, dtype)
    return tree


def _raw(path: tuple[str | int, ...]) -> str:
    """The raw frame's column for a field path: its object keys joined (a list index is read
    from the list column by `_expr`)."""
    return ".".join(str(step) for step in path if isinstance(step, str))


def _raw_schema(tree: _Tree, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, sub in tree.items():
        if isinstance(sub, dict):
            out.update(_raw_schema(sub, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = sub
    return out


def _attr(key: str, i: int) -> str:
    ok = key.isidentifier() and not key.startswith("_") and not keyword.iskeyword(key)
    return key if ok else f"f{i}_"


_SCALARS: dict[Any, type] = {pl.String: str, pl.Int64: int, pl.Float64: float, pl.Boolean: bool}


def _leaf_type(dtype: Any, name: str) -> Any:
    """The msgspec type of a leaf: the column's JSON type, or null."""
    if isinstance(dtype, pl.List):
        inner = dtype.inner
        item = _leaf_item_type(dtype) if isinstance(inner, pl.Struct) else _SCALARS[inner]
        return list[item | None] | None  # type: ignore[valid-type]  # built at run time
    return _SCALARS[dtype] | None


@cache
def _leaf_item_type(dtype: Any) -> Any:
    """The struct type of the objects of a list-of-objects column."""
    fields = [
        (_attr(f.name, i), _leaf_type(f.dtype, f.name), msgspec.field(default=None, name=f.name))
        for i, f in enumerate(dtype.inner.fields)
    ]
    return msgspec.defstruct("Item", fields, gc=False)


@dataclass(frozen=True)
class _Node:
    """A decoded object: its struct type, and per field the raw column or the child object."""

    struct: Any
    fields: tuple[tuple[str, Any, _Node | None], ...]  # (raw column, leaf dtype, child)
    empty: Any  # an instance with every field null (for an absent object)


def _node(tree: _Tree, prefix: str, name: str) -> _Node:
    specs = []
    fields = []
    for i, (key, sub) in enumerate(tree.items()):
        child = _node(sub, f"{prefix}{key}.", f"{name}_{i}") if isinstance(sub, dict) else None
        typ = child.struct | None if child is not None else _leaf_type(sub, f"{name}_{i}")
        specs.append((_attr(key, i), typ, msgspec.field(default=None, name=key)))
        fields.append((f"{prefix}{key}", None if child else sub, child))
    struct = msgspec.defstruct(f"Record_{name}", specs, gc=False)
    return _Node(struct, tuple(fields), struct())


@cache
def _decoder(decision: tuple[Column, ...], startup: bool) -> tuple[_Node, Any]:
    node = _node(_tree(decision, startup), "", "startup" if startup else "decision")
    return node, msgspec.json.Decoder(node.struct).decode


# Up to this many fields a struct's columns are read field by field (one C-level map each);
# wider ones are transposed from their tuples in one `zip`: a tuple per struct (~150 ns) costs
# what several maps do. For 100,000 decisions the 15-field record took 73 ms by tuples against
# 86-136 field by field; the one-field `validation` 17.6 ms with a list of stand-ins for the
# absent ones, 10.4 through getattr's default.
_BY_FIELD = 4


def _struct_columns(
    values: Sequence[Any], struct: Any, empty: Any = None
) -> Sequence[Sequence[Any]]:
    """The columns of a run of structs of one type, one sequence per field in field order.
    `empty`: the instance an absent object (None) reads as, every field null; None when no
    object in `values` can be absent."""
    names = struct.__struct_fields__
    if len(names) <= _BY_FIELD:
        if empty is None:
            return [list(map(getter, values)) for getter in _getters(struct)]
        # getattr's default reads an absent object's fields as null: no list of stand-ins
        return [
            list(map(getattr, values, itertools.repeat(n), itertools.repeat(None))) for n in names
        ]
    if empty is not None:
        values = [v or empty for v in values]  # a Struct is true
    return list(zip(*map(astuple, values), strict=True)) if values else [()] * len(names)


@cache
def _getters(struct: Any) -> tuple[operator.attrgetter[Any], ...]:
    return tuple(map(operator.attrgetter, struct.__struct_fields__))


def _flatten(values: Sequence[Any], node: _Node, out: dict[str, Any], top: bool = True) -> None:
    """Columns of the leaves under `node` from its decoded structs (None: the object absent,
    read as one with every field null; the records themselves are never absent)."""
    columns = _struct_columns(values, node.struct, None if top else node.empty)
    for (raw, dtype, child), col in zip(node.fields, columns, strict=True):
        if child is not None:
            _flatten(col, child, out, top=False)
        elif isinstance(dtype, pl.List) and isinstance(dtype.inner, pl.Struct):
            out[raw] = _object_lists(col, dtype)
        else:
            out[raw] = col


def _object_lists(col: Sequence[Any], dtype: Any) -> pl.Series:
    """A list-of-objects column from lists of structs, built from its flat fields and offsets:
    polars builds one from Python dicts a row at a time, ~50x slower. A null item is dropped
    here, as the reference drops it (polars' `list.drop_nulls` afterwards cost ~1 us a row).
    Each step is a C-level map or polars, except the lengths; the arrays go through polars, not
    `pa.array`, which imports pandas (a second of start-up) to check its argument."""
    flat = list(itertools.chain.from_iterable(filter(None, col)))
    if True in map(operator.is_, flat, itertools.repeat(None)):  # rare: a JSON null in a list
        col = [v if v is None else [o for o in v if o is not None] for v in col]
        flat = list(itertools.chain.from_iterable(filter(None, col)))
    absent = pl.Series([*map(operator.is_, col, itertools.repeat(None)), False])
    lengths = [len(v) if v else 0 for v in col]
    ends = pl.Series(list(itertools.accumulate(lengths, initial=0)), dtype=pl.Int32)
    # A null offset makes its row a null list (Arrow's rule; its next offset is the same): a
    # validity mask instead would make `from_arrays` import pyarrow.compute (~80 ms).
    offsets = pl.select(pl.when(absent).then(None).otherwise(ends)).to_series()
    fields = dtype.inner.fields
    columns = _struct_columns(flat, _leaf_item_type(dtype))
    items = pl.DataFrame(
        {f.name: pl.Series(c, dtype=f.dtype) for f, c in zip(fields, columns, strict=True)},
        schema={f.name: f.dtype for f in fields},
    ).to_struct()
    lists = pa.ListArray.from_arrays(offsets.to_arrow(), items.to_arrow())
    return pl.Series(ArrowArray(lists)).cast(dtype)  # not pl.from_arrow: see audit/arrowio.py


def _expr(name: str, dtype: Any, path: tuple[str | int, ...]) -> pl.Expr:
    e = pl.col(_raw(path))
    if isinstance(path[-1], int):
        e = e.list.get(path[-1], null_on_oob=True)
    elif isinstance(dtype, pl.List) and not isinstance(dtype.inner, pl.Struct):
        # The reference keeps only the strings of a list (`_object_lists` drops null objects).
        e = e.list.drop_nulls()
    return e.cast(dtype).alias(name)


def _columns(columns: list[Column]) -> list[pl.Expr]:
    return [_expr(n, t, p) for n, t, p in columns if p]


def _columns_of(lines: Sequence[bytes], decision: tuple[Column, ...], startup: bool) -> _Out:
    node, decode = _decoder(decision, startup)
    out: _Out = {}
    _flatten(list(map(decode, lines)), node, out)
    return out


_Out = dict[str, Any]


def _nulls(dtype: Any, n: int) -> pl.Series:
    return pl.repeat(None, n, dtype=dtype, eager=True)


def _parse(lines: list[bytes], decision: tuple[Column, ...]) -> pl.DataFrame | None:
    """All `lines` of a batch of files, in order, with `_type` and their line numbers through
    the batch; None to decline.

    Startup fields cost time on every line even where absent, so the batch is decoded with the
    decision fields only, and the few `navigator_startup` lines again with the startup fields
    too, which fill the startup-only columns at their rows (the fields both read are the same
    values from the same bytes).
    """
    try:
        with gc_paused():  # a million small objects, none garbage
            n = len(lines)
            out = _columns_of(lines, decision, False)
            types = map(operator.eq, out["_type"], itertools.repeat(_STARTUP_TYPE))
            at = list(itertools.compress(range(n), types))
            raw_schema = _raw_schema(_tree(decision, True))
            if at:
                full = _columns_of([lines[i] for i in at], decision, True)
                for raw, values in full.items():
                    if raw not in out:  # null but at the startups (no Python list per line)
                        dtype = raw_schema[raw]
                        got = (
                            values
                            if isinstance(values, pl.Series)
                            else pl.Series(values, dtype=dtype)
                        )
                        out[raw] = _nulls(dtype, n).scatter(at, got)
            for raw in raw_schema.keys() - out.keys():
                out[raw] = _nulls(raw_schema[raw], n)  # no startup line in the batch
            frame = pl.DataFrame(out, schema=raw_schema)
    except (msgspec.DecodeError, ValueError, TypeError, OverflowError, RecursionError):
        return None
    except pl.exceptions.PolarsError:
        return None
    return frame.with_columns(pl.int_range(1, len(lines) + 1, dtype=pl.Int64).alias(_ROW))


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
_ORPHAN = "__orphan"


def _finite_numbers(blob: bytes) -> bool:
    """False when some number in `blob` overflows a double (orjson rejects its line)."""
    if not may_overflow(blob):
        return True
    for line in blob.splitlines():  # rare (a file with a candidate): orjson decides per line
        if may_overflow(line):
            try:
                orjson.loads(line)
            except orjson.JSONDecodeError:
                return False
    return True


def clean(blob: bytes) -> bool:
    """True when the fast path may try this file: the text checks msgspec's decoding leaves out
    pass (the file ends in a newline, is UTF-8, and no number overflows)."""
    if not blob.endswith(b"\n"):
        return False
    if not blob.isascii():  # a word-at-a-time test: most logs need no decoding at all
        try:
            blob.decode("utf-8")  # msgspec does not check the strings it skips
        except UnicodeDecodeError:
            return False
    return _finite_numbers(blob)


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
    """Frames of several clean logs decoded as one (in order), or None to decline them all.

    Small files would cost the reader a dozen frame operations each, whatever their size; one
    decode and one pass over a batch of files, with every per-file step (the governing startup,
    the session id) a fill over the file's lines, makes the cost per line instead. Every source must
    be `clean`. Line numbers, issues and frames are exactly those of reading each file alone.
    """
    split = [src.blob.split(b"\n")[:-1] for src in sources]  # each blob ends in a newline
    lines = [len(part) for part in split]
    frame = _parse(list(itertools.chain.from_iterable(split)), decision)
    del split
    if frame is None:
        return None
    starts = list(itertools.accumulate([0, *lines[:-1]]))
    # Each file's index on each of its lines (every clean file has a line: it ends in "\n").
    owner = pl.select(
        pl.int_range(len(lines), dtype=pl.Int64).repeat_by(pl.Series(lines)).explode().alias(_FILE)
    ).to_series()
    per_file = {
        "__first": pl.Series(starts, dtype=pl.Int64),
        "__name": pl.Series([src.name for src in sources], dtype=pl.String),
        "__group": pl.Series([src.group for src in sources], dtype=pl.String),
        "__stem": pl.Series([src.stem for src in sources], dtype=pl.String),
    }
    # One lazy plan for everything below, collected at once: the shared part is computed once
    # and each output reads only the columns it selects (the eager steps copied every column
    # of the wide frame at each filter).
    lf = frame.lazy().with_columns(owner, *(v.gather(owner).alias(k) for k, v in per_file.items()))
    # Rows are every line of the batch in order (row i is line i + 1), so "the latest such line
    # of this file" is a forward fill of line numbers, kept when it is past the file's first
    # line, and the value at it a gather: no window or join over the wide frame.
    row, first, sid = pl.col(_ROW), pl.col("__first"), pl.col("session_id").cast(pl.String)
    startup_at = pl.when(pl.col("_type") == _STARTUP_TYPE).then(row).forward_fill()
    named = (pl.col("_type") == "session_start") & (sid.str.len_bytes() > 0)
    session_at = pl.when(named).then(row).forward_fill()
    lf = lf.with_columns(
        (row - first).alias("__local"),
        pl.when(startup_at > first).then(startup_at).alias(_STARTUP_AT),
        pl.when(session_at > first)
        .then(sid.gather((session_at - 1).fill_null(0)))
        .otherwise(pl.col("__stem"))
        .alias(_SESSION),
    )
    unknown_q = lf.filter(
        ~pl.col("_type").is_in(sorted(KNOWN_TYPES)) | pl.col("_type").is_null()
    ).select(_FILE, "__name", "__local", "_type")
    counts_q = lf.group_by("_type").len().drop_nulls()
    startups_q = (
        lf.filter(pl.col("_type") == "navigator_startup")
        .select(
            pl.col("__name").alias("file"),
            pl.col("__local").alias("line"),
            pl.col("__group").alias("session_group"),
            pl.col(_SESSION).alias("session_id"),
            *_columns(STARTUP),
        )
        .cast(schema(STARTUP))  # type: ignore[arg-type]
    )
    # The governing startup's fields (its row is line _STARTUP_AT), under names no record
    # field can clash with; gathered over all lines, before the decisions are picked.
    at = (pl.col(_STARTUP_AT) - 1).fill_null(0)
    governing = [
        pl.when(pl.col(_STARTUP_AT).is_not_null())
        .then(pl.col(src).gather(at).cast(dtype))
        .alias(f"__g_{ctx}")
        for ctx, src, dtype in _GOVERNING
    ]
    decisions_q = (
        lf.with_columns(governing)
        .filter(pl.col("_type") == "decision")
        .select(
            pl.col("__name").alias("file"),
            pl.col("__local").alias("line"),
            pl.col("__group").alias("session_group"),
            pl.col(_SESSION).alias("session_id"),
            *(pl.col(f"__g_{ctx}").alias(ctx) for ctx, _, _ in _GOVERNING),
            *_columns(list(decision)),
            pl.col(_FILE),
            pl.col(_STARTUP_AT).is_null().alias(_ORPHAN),
        )
        .cast(schema(CONTEXT + list(decision)))  # type: ignore[arg-type]
    )
    unknown, kinds, startups, dec = pl.collect_all([unknown_q, counts_q, startups_q, decisions_q])
    issues: list[tuple[int, Issue]] = []
    for f, name, line, k in unknown.iter_rows():
        issues.append(
            (f, Issue(name, line, "unknown_type", f"unknown record type {k!r} skipped", False))
        )
    counts = {k: c for k, c in kinds.iter_rows() if k in KNOWN_TYPES}
    orphans = dec.filter(pl.col(_ORPHAN)).select(_FILE, "file", "line")
    for f, name, line in orphans.iter_rows():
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
    issues.sort(key=lambda fi: (fi[0], fi[1].line or 0))
    decisions = dec.drop(_FILE, _ORPHAN)
    return FastFile(decisions, startups, [i for _, i in issues], counts)
