"""Memory records <-> Arrow tables with real types: timestamps, maps, structs (parquet only)."""

from __future__ import annotations

from typing import Any

import orjson
import polars as pl
import pyarrow as pa

from sasctl.audit.dataset import epoch_us, epoch_us_expr
from sasctl.extract.files import MAP_FLOAT, MAP_INT, PARQUET_SCHEMAS, STRUCT, TIME
from sasctl.fileio import dumps_canonical

US = pa.timestamp("us", tz="UTC")
_MAPS = {MAP_INT: pa.map_(pa.string(), pa.int64()), MAP_FLOAT: pa.map_(pa.string(), pa.float64())}


def _arrow_type(dtype: Any) -> pa.DataType | None:
    if dtype == STRUCT:
        return None  # inferred
    if isinstance(dtype, str):
        return _MAPS[dtype]
    if dtype == TIME:
        return US
    return pl.Series([], dtype=dtype).to_arrow().type


def _column(dtype: Any, values: list[Any]) -> pa.Array:
    if dtype == TIME:
        return pa.array([epoch_us(v) for v in values], type=US)
    if isinstance(dtype, str) and dtype in _MAPS:
        items = [None if v is None else sorted(v.items()) for v in values]
        return pa.array(items, type=_MAPS[dtype])
    if dtype == STRUCT:
        # Every key any record has; a record's missing keys are null. No key at all: an empty
        # struct cannot be written, so the column is a null struct.
        if not any(v for v in values):
            return pa.array([None] * len(values), type=pa.struct([("_", pa.string())]))
        try:
            return pa.array([v if v else None for v in values])
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            # One key holding values of different types: a map of canonical JSON texts.
            texts = [
                None
                if v is None
                else sorted((k, dumps_canonical(x).decode()) for k, x in v.items())
                for v in values
            ]
            return pa.array(texts, type=pa.map_(pa.string(), pa.string()))
    return pa.array(values, type=_arrow_type(dtype))


def records_table(stem: str, records: list[dict[str, Any]]) -> pa.Table:
    """One memory file's records as a typed Arrow table (columns no record has are left out)."""
    schema = PARQUET_SCHEMAS[stem]
    present = [n for n in schema if any(n in r for r in records) or not records]
    return pa.table({n: _column(schema[n], [r.get(n) for r in records]) for n in present})


def m5_table(m5: pl.DataFrame) -> pa.Table:
    """The M5 frame with its timestamp as timestamp[us, UTC]."""
    if "timestamp" in m5.columns:
        m5 = m5.with_columns(epoch_us_expr("timestamp"))
    return m5.to_arrow()


def from_parquet(frame: pl.DataFrame) -> pl.DataFrame:
    """Typed parquet columns back to the JSON-shaped values: timestamps as float seconds."""
    times = [c for c, t in frame.schema.items() if isinstance(t, pl.Datetime)]
    return frame.with_columns((pl.col(c).dt.epoch("us") / 1e6).alias(c) for c in times)


def _is_pairs(v: Any) -> bool:
    return isinstance(v, list) and all(
        isinstance(e, dict) and set(e) == {"key", "value"} for e in v
    )


def plain(stem: str, record: dict[str, Any]) -> dict[str, Any]:
    """A parquet row as the JSONL record: maps -> dicts, struct keys a POI lacks dropped."""
    schema = PARQUET_SCHEMAS.get(stem, {})
    out = dict(record)
    for k, dtype in schema.items():
        v = record.get(k)
        if isinstance(v, list) and dtype in _MAPS and _is_pairs(v):
            out[k] = {e["key"]: e["value"] for e in v}
        elif dtype == STRUCT:
            if isinstance(v, list) and _is_pairs(v):  # the JSON-text fallback
                out[k] = {e["key"]: orjson.loads(e["value"]) for e in v}
            elif isinstance(v, dict):
                out[k] = {kk: vv for kk, vv in v.items() if vv is not None and kk != "_"}
            elif v is None and k in record:
                out[k] = {}
    return out
