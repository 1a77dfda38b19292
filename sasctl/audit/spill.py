"""Decision frames spilled to temporary parquet parts, scanned back as one lazy plan.

`extract` on more logs than fit in memory (`reader.SPILL_BYTES`) never holds the decision
frame: each unit of files (`audit/pool.py`) is read where it is parsed, written as parts
partitioned by UTC day (`date=<YYYY-MM-DD>/u<unit>.parquet`, the `date` in the path only, as
`sasctl export` writes it), and the extractors' lazy queries stream the parts as they stream an
exported dataset: M5 and M2's evidence one day's parts at a time. The parts live in a
temporary directory that `Spill.close` (or the interpreter's exit) removes.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import polars as pl

from sasctl.audit.dataset import DAY, NULL_PARTITION, day_expr
from sasctl.errors import UsageError, first_line, located

PARTS = "date=*/*.parquet"


class Spill:
    """A temporary directory of decision parts (made in TMPDIR, or in `where`)."""

    def __init__(self, where: Path | None = None) -> None:
        try:
            self._dir = tempfile.TemporaryDirectory(prefix="sasctl-spill-", dir=where)
        except OSError as exc:
            raise _unwritable(where or tempfile.gettempdir(), exc) from None
        self.root = Path(self._dir.name)

    def scan(self, schema: dict[str, Any]) -> pl.LazyFrame:
        """Every part as one plan of the `schema` columns plus `date`, in no particular order."""
        parts = sorted(self.root.glob(PARTS))
        if not parts:
            return pl.LazyFrame(schema={**schema, DAY: pl.String})
        scan = pl.scan_parquet(parts, hive_partitioning=True, hive_schema={DAY: pl.String})
        return scan.select(*schema, DAY)

    def close(self) -> None:
        """Remove the parts."""
        self._dir.cleanup()


def write_parts(root: Path, unit: int, decisions: pl.DataFrame) -> int:
    """Write one unit's decisions under `root`, a part per UTC day; returns the rows written.

    Several processes write into one root at once: each part's name carries its unit.
    """
    if decisions.is_empty():
        return 0
    days = decisions.with_columns(day_expr()).partition_by(DAY, as_dict=True)
    for (day,), part in days.items():
        where = root / f"{DAY}={NULL_PARTITION if day is None else day}"
        path = where / f"u{unit:06d}.parquet"
        # lz4: a part is read back a few times, soon; zstd would cost more than it saves.
        # (Written in place: the directory is this run's own, and removed whole.)
        try:
            where.mkdir(exist_ok=True)
            part.drop(DAY).write_parquet(path, compression="lz4")
        except (OSError, pl.exceptions.PolarsError) as exc:
            raise _unwritable(path, exc) from None
    return decisions.height


def _unwritable(where: object, exc: BaseException) -> UsageError:
    why = exc.strerror if isinstance(exc, OSError) and exc.strerror else first_line(exc)
    return UsageError(
        located(
            where,
            f"cannot write the temporary decision parts ({why}); "
            "set TMPDIR to a writable disk with room",
        )
    )
