"""Worker processes over files (`--jobs`): the same frames, reports and memory as one process."""

from __future__ import annotations

from pathlib import Path

import pytest
from polars.testing import assert_frame_equal

from sasctl.audit import pool, read_logs, reader
from sasctl.audit import validate as validate_mod
from sasctl.audit.discover import discover
from sasctl.errors import UsageError
from tests.conftest import DATASET, FIXTURES, run_cli
from tests.memory_logs import hand_logs

# Clean logs (the fast path), the broken fixtures (the reference path's issues), 2.1 logs.
MIXED = [*sorted(DATASET.glob("session_a/audits/*.jsonl"))[:3], DATASET / "session_c",
         FIXTURES / "logs"]  # fmt: skip


@pytest.fixture
def small_units(monkeypatch: pytest.MonkeyPatch) -> None:
    """Pool even tiny inputs, in units of a file or two, so the fixtures cross unit edges."""
    monkeypatch.setattr(reader, "POOL_MIN_BYTES", 0)
    monkeypatch.setattr(validate_mod, "POOL_MIN_BYTES", 0)
    monkeypatch.setattr(pool, "MIN_UNIT_BYTES", 1)


def test_units_cover_the_files_in_order() -> None:
    files = discover(MIXED)
    for jobs in (1, 2, 3):
        parts = pool.units(files, jobs, 1 << 30)
        assert [f for u in parts for f in u] == files
        assert all(parts)


def test_units_are_capped(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pool, "MIN_UNIT_BYTES", 1)
    files = discover([DATASET])
    parts = pool.units(files, 1, 20_000)
    assert len(parts) > 10
    assert all(pool.total_bytes(u[:-1]) < 20_000 for u in parts)


@pytest.mark.parametrize("bad", [0, -1, 257])
def test_jobs_out_of_range_names_the_option(bad: int) -> None:
    with pytest.raises(UsageError, match="jobs"):
        pool.check_jobs(bad)


def test_default_jobs_is_the_core_count() -> None:
    assert pool.check_jobs(None) == pool.default_jobs() >= 1


def test_parallel_read_equals_one_process(small_units: None) -> None:
    one = read_logs(MIXED, jobs=1)
    two = read_logs(MIXED, jobs=2)
    assert_frame_equal(one.decisions, two.decisions)
    assert_frame_equal(one.startups, two.startups)
    assert one.issues == two.issues and one.counts == two.counts and one.files == two.files
    assert one.issues  # the broken fixtures went the reference way, inside workers too


def test_parallel_validate_equals_one_process(small_units: None) -> None:
    one = validate_mod.validate_paths(MIXED, jobs=1)
    two = validate_mod.validate_paths(MIXED, jobs=2)
    assert one.as_dict() == two.as_dict()
    assert not one.valid


def test_extract_jobs_give_byte_identical_memory(small_units: None, tmp_path: Path) -> None:
    logs_dirs = sorted({str(p.parent) for p in hand_logs(tmp_path / "logs")})
    outs = []
    for jobs in ("1", "2"):
        out = tmp_path / f"mem{jobs}"
        r = run_cli("extract", *logs_dirs, str(DATASET / "session_a"), "--memory", str(out),
                    "--platforms", "xplorer-b,xplorer-c", "--jobs", jobs, "-q")  # fmt: skip
        assert r.returncode == 0, r.stderr
        outs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert outs[0] == outs[1] and len(outs[0]) >= 5


def test_cli_rejects_zero_jobs() -> None:
    r = run_cli("validate", str(DATASET / "session_c"), "--jobs", "0")
    assert r.returncode == 2 and "--jobs 0" in r.stderr
