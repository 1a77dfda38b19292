"""Logs too big to hold: decisions spilled to temporary parquet parts, the same memory written."""

from __future__ import annotations

from pathlib import Path

import polars as pl
import pytest
from polars.testing import assert_frame_equal

from sasctl.audit import read_logs, reader, scan_logs
from sasctl.audit.dataset import DAY, NULL_PARTITION
from sasctl.env import default_env
from sasctl.extract import ExtractOptions, run_extract
from sasctl.extract.frame import USED
from tests.conftest import DATASET, FIXTURES
from tests.test_parallel import MIXED, _synthetic, small_units  # noqa: F401


def _extract(logs: list[Path], out: Path, jobs: int) -> tuple[dict[str, bytes], object]:
    env = default_env()
    done = run_extract(
        logs, out, env, ExtractOptions(env.policy.promotion, ("xplorer-b",)), jobs=jobs
    )
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}, done


@pytest.mark.usefixtures("small_units")
@pytest.mark.parametrize("jobs", [1, 2])
def test_spilled_extract_writes_the_same_memory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, jobs: int
) -> None:
    """Clean and broken logs, fleets logging at the same times, a rotated session: spilled or
    held, one process or two, the memory files and the report are the same."""
    logs = [*MIXED, *_synthetic(tmp_path / "logs")]
    held, held_result = _extract(logs, tmp_path / "held", 1)
    made: list[Path] = []
    real = reader.Spill

    def spy() -> reader.Spill:
        s = real()
        made.append(s.root)
        return s

    monkeypatch.setattr(reader, "SPILL_BYTES", -1)
    monkeypatch.setattr(reader, "Spill", spy)
    spilled, spilled_result = _extract(logs, tmp_path / "spilled", jobs)
    assert made and not made[0].exists()  # the parts were made, and removed after
    assert spilled == held and len(held) >= 5
    for name in ("logs", "decisions", "counts", "warnings", "map_note"):
        assert getattr(spilled_result, name) == getattr(held_result, name), name
    assert any(w.startswith("skipped:") for w in held_result.warnings)  # type: ignore[attr-defined]


def test_spilled_scan_holds_the_frame_by_day(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The parts are the frame's rows, one folder per UTC day (undated rows in Hive's null
    partition), and the scan reads them back with their day."""
    log = DATASET / "session_a" / "audits" / "audit_20260422_133920.jsonl"
    undated = tmp_path / "undated.jsonl"
    lines = log.read_bytes().splitlines(keepends=True)
    undated.write_bytes(b"".join([*lines[:2], lines[2].replace(b'"timestamp"', b'"when"', 1)]))
    paths = [DATASET / "session_b", log, undated]
    monkeypatch.setattr(reader, "SPILL_BYTES", -1)
    scan = scan_logs(paths, USED)
    try:
        assert scan.in_memory is None and scan.spill is not None
        days = sorted(p.name for p in scan.spill.root.iterdir())
        assert f"{DAY}={NULL_PARTITION}" in days and len(days) >= 3
        got = scan.decisions.collect().sort("file", "line")
    finally:
        scan.close()
    want = read_logs(paths, USED).decisions.sort("file", "line")
    assert_frame_equal(got.drop(DAY), want)
    assert got.filter(pl.col("timestamp").is_null())[DAY].null_count() == 1
    assert got[DAY].null_count() == 1


def test_nothing_to_spill(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(reader, "SPILL_BYTES", -1)
    empty = tmp_path / "empty.jsonl"
    empty.write_bytes(b"")
    scan = scan_logs([empty, FIXTURES / "logs" / "broken" / "r04_empty_file.jsonl"], USED)
    try:
        assert scan.decisions.collect().height == 0
        assert DAY in scan.decisions.collect_schema()
    finally:
        scan.close()


def test_an_unwritable_tmpdir_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import tempfile

    from tests.conftest import run_cli

    monkeypatch.setattr(reader, "SPILL_BYTES", -1)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "missing"))
    out = tmp_path / "memory"
    r = run_cli("extract", str(DATASET / "session_c"), "--memory", str(out), "-q")
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.strip().splitlines()
    assert "missing" in line and "set TMPDIR" in line and "Traceback" not in r.stderr
    assert not out.exists()
