"""Memory parquet a data team can query: real timestamps, maps and structs, M5 join keys."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from sasctl.env import default_env
from sasctl.extract import ExtractOptions, MemoryFormat, run_extract
from sasctl.extract.arrow import epoch_us
from sasctl.extract.read import read_memory
from tests.conftest import AC_LOGS

PLATFORMS = ("xplorer-b", "xplorer-c")
US_UTC = pa.timestamp("us", tz="UTC")


@pytest.fixture(scope="module")
def snapshots(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    env = default_env()
    opts = ExtractOptions(env.policy.promotion, PLATFORMS)
    root = tmp_path_factory.mktemp("mem")
    run_extract([AC_LOGS], root / "pq", env, opts, MemoryFormat.parquet)
    run_extract([AC_LOGS], root / "jsonl", env, opts, MemoryFormat.jsonl)
    return root / "pq", root / "jsonl"


def test_types_are_timestamps_maps_and_structs(snapshots: tuple[Path, Path]) -> None:
    pqdir, _ = snapshots
    m1 = pq.read_schema(pqdir / "M1_environment.parquet")
    assert m1.field("last_observed").type == US_UTC
    assert pa.types.is_struct(m1.field("attributes").type)
    assert {f.name for f in m1.field("attributes").type} >= {"floor", "location_description"}
    assert m1.field("visit_count_by_platform").type == pa.map_(pa.string(), pa.int64())
    assert m1.field("success_rate_by_platform").type == pa.map_(pa.string(), pa.float64())
    m3 = pq.read_schema(pqdir / "M3_operator_preferences.parquet")
    assert m3.field("method_distribution").type == pa.map_(pa.string(), pa.int64())
    assert m3.field("last_seen").type == US_UTC
    m4 = pq.read_schema(pqdir / "M4_platform_capabilities.parquet")
    assert m4.field("signature_distribution").type == pa.map_(pa.string(), pa.int64())
    m5 = pq.read_schema(pqdir / "M5_task_history.parquet")
    assert m5.field("timestamp").type == US_UTC
    assert {"file", "line", "session_id"} <= set(m5.names)


def test_an_m5_row_joins_back_to_its_audit_record(snapshots: tuple[Path, Path]) -> None:
    pqdir, _ = snapshots
    rows = pq.read_table(pqdir / "M5_task_history.parquet").to_pylist()
    assert len(rows) == 165
    for row in rows[::20]:
        rec = json.loads(Path(row["file"]).read_text().splitlines()[row["line"] - 1])
        assert rec["_type"] == "decision" and rec["instruction"] == row["instruction"]
        assert abs(rec["timestamp"] - row["timestamp"].timestamp()) < 1e-6


TIMES = ("last_observed", "last_updated", "last_seen", "last_startup", "timestamp")


def _to_us(rec: dict[str, Any]) -> dict[str, Any]:
    # timestamp[us] keeps microseconds; the JSONL floats carry a digit or two more.
    return {k: epoch_us(v) if k in TIMES else v for k, v in rec.items()}


def test_parquet_reads_back_as_the_jsonl_records(snapshots: tuple[Path, Path]) -> None:
    a, b = (read_memory(d) for d in snapshots)
    for ours, theirs in (
        (a.m1, b.m1),
        (a.m2, b.m2),
        (a.m3, b.m3),
        (list(a.m4.values()), list(b.m4.values())),
    ):
        assert [_to_us(r) for r in ours] == [_to_us(r) for r in theirs]
    assert [_to_us(r) for r in a.m5.drop("file", "line", "session_id").to_dicts()] == [
        _to_us(r) for r in b.m5.to_dicts()
    ]
