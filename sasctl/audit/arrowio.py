"""Arrow data into polars without pyarrow's conversions, and frames as Arrow IPC bytes.

polars' own pyarrow conversion (`pl.from_arrow`, `pl.Series(pa_array)`) imports
`pyarrow.compute` (~80 ms in every process); the Arrow C data interface (`__arrow_c_array__`,
`__arrow_c_stream__`) hands the same buffers over without it.

A pool worker's decision frame comes back to this process as an Arrow IPC stream with polars'
own string views (`to_ipc`/`from_ipc`): a pickled polars frame is re-serialised on both sides
(~10 ms each way for 20,000 decisions), while the IPC stream is written in ~5 ms and imported
without copying (~0.3 ms). The frame read back equals the one written, dtypes included.
"""

from __future__ import annotations

from typing import Any

import polars as pl
import pyarrow as pa


class ArrowArray:
    """An Arrow array seen only through the Arrow C data interface (`pl.Series(ArrowArray(a))`)."""

    def __init__(self, array: Any) -> None:
        self._array = array

    def __arrow_c_array__(self, requested_schema: object | None = None) -> tuple[object, object]:
        schema, array = self._array.__arrow_c_array__(requested_schema)
        return schema, array


class ArrowStream:
    """An Arrow stream seen only through the Arrow C stream interface (`pl.DataFrame(...)`)."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def __arrow_c_stream__(self, requested_schema: object | None = None) -> object:
        return self._stream.__arrow_c_stream__(requested_schema)


def to_ipc(frame: pl.DataFrame) -> bytes:
    """`frame` as an Arrow IPC stream (polars' newest Arrow types: string views, no copies)."""
    table = frame.to_arrow(compat_level=pl.CompatLevel.newest())
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)
    return bytes(sink.getvalue())


def from_ipc(data: bytes) -> pl.DataFrame:
    """The frame `to_ipc` wrote (its buffers stay those of `data`)."""
    return pl.DataFrame(ArrowStream(pa.ipc.open_stream(data)))
