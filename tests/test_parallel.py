"""Worker processes over files (`--jobs`): the same frames, reports and memory as one process."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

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
def small_units(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[int]]:
    """Pool even tiny inputs, in units of a file or two, so the fixtures cross unit edges;
    yields the number of units each pooled call shared out (so a test sees the pool ran)."""
    monkeypatch.setattr(reader, "POOL_MIN_BYTES", 0)
    monkeypatch.setattr(validate_mod, "POOL_MIN_BYTES", 0)
    monkeypatch.setattr(pool, "MIN_UNIT_BYTES", 1)
    shared: list[int] = []

    def counted(fn: Any, items: Any, jobs: int, *args: Any, **kw: Any) -> Any:
        if jobs > 1:
            shared.append(len(items))
        return pool.ordered_map(fn, items, jobs, *args, **kw)

    monkeypatch.setattr(reader, "ordered_map", counted)
    monkeypatch.setattr(validate_mod, "ordered_map", counted)
    yield shared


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


def _slow_square(x: int) -> tuple[int, int]:
    import os
    import time

    time.sleep(0.02)
    return x * x, os.getpid()


def test_stealing_pool_keeps_order_and_works_here_too() -> None:
    """With `steal`, this process does items no worker has started (while the worker starts,
    it does the tail), and the results still come back in input order."""
    import os

    items = list(range(24))
    got = list(pool.ordered_map(_slow_square, items, 2, steal=True))
    assert [v for v, _ in got] == [x * x for x in items]
    pids = {p for _, p in got}
    assert os.getpid() in pids and len(pids) == 2  # one worker for 2 jobs, and this process
    assert got[-1][1] == os.getpid()  # the last item was stolen back before any worker ran it


def _pack(result: tuple[int, int]) -> tuple[str, int, int]:
    import os

    return "packed", result[0], os.getpid()


def _unpack(packed: tuple[str, int, int]) -> tuple[int, int]:
    assert packed[0] == "packed"
    return packed[1], -packed[2]  # a worker's result, marked by a negative pid


def _polars_threads(_: int) -> tuple[int, int]:
    import os

    import polars as pl

    return pl.thread_pool_size(), os.getpid()


def test_workers_run_polars_on_one_thread() -> None:
    """Each worker is one of the jobs' cores: polars in it has one thread (audit/workerenv.py),
    unless POLARS_MAX_THREADS says otherwise."""
    import os

    want = int(os.environ.get("POLARS_MAX_THREADS", "1"))
    got = list(pool.ordered_map(_polars_threads, list(range(6)), 3))
    workers = [n for n, pid in got if pid != os.getpid()]
    assert workers and all(n == want for n in workers)


@pytest.mark.parametrize("steal", [False, True])
def test_codec_packs_only_what_workers_send(steal: bool) -> None:
    """A Codec's `pack` runs in the worker and `unpack` here; results of this process are
    used unpacked; order is kept either way."""
    import os

    items = list(range(16))
    codec = pool.Codec(_pack, _unpack)
    got = list(pool.ordered_map(_slow_square, items, 2, steal=steal, codec=codec))
    assert [v for v, _ in got] == [x * x for x in items]
    here = [p for _, p in got if p > 0]
    there = {-p for _, p in got if p < 0}
    assert here and all(p == os.getpid() for p in here)
    assert there and os.getpid() not in there


def test_frames_cross_as_arrow_ipc_unchanged(tmp_path: Path) -> None:
    """The decision frame as a worker sends it (audit/arrowio.py) reads back equal, dtypes
    included: list-of-object columns, nulls, strings of any length, an empty frame."""
    from sasctl.audit.arrowio import from_ipc, to_ipc

    log = read_logs([*hand_logs(tmp_path), *MIXED])
    for frame in (log.decisions, log.startups, log.decisions.head(0), log.decisions[3:9]):
        back = from_ipc(to_ipc(frame))
        assert back.schema == frame.schema
        assert_frame_equal(back, frame)


@pytest.mark.parametrize("bad", [0, -1, 257])
def test_jobs_out_of_range_names_the_option(bad: int) -> None:
    with pytest.raises(UsageError, match="jobs"):
        pool.check_jobs(bad)


def test_default_jobs_is_the_core_count() -> None:
    assert pool.check_jobs(None) == pool.default_jobs() >= 1


def test_parallel_read_equals_one_process(small_units: list[int]) -> None:
    one = read_logs(MIXED, jobs=1)
    two = read_logs(MIXED, jobs=2)
    assert small_units and small_units[0] > 2
    assert_frame_equal(one.decisions, two.decisions)
    assert_frame_equal(one.startups, two.startups)
    assert one.issues == two.issues and one.counts == two.counts and one.files == two.files
    assert one.issues  # the broken fixtures went the reference way, inside workers too


def test_parallel_validate_equals_one_process(small_units: list[int]) -> None:
    one = validate_mod.validate_paths(MIXED, jobs=1)
    two = validate_mod.validate_paths(MIXED, jobs=2)
    assert small_units and small_units[0] > 2
    assert one.as_dict() == two.as_dict()
    assert not one.valid


def test_extract_jobs_give_byte_identical_memory(small_units: list[int], tmp_path: Path) -> None:
    logs_dirs = sorted({str(p.parent) for p in hand_logs(tmp_path / "logs")})
    outs = []
    for jobs in ("1", "2"):
        out = tmp_path / f"mem{jobs}"
        r = run_cli("extract", *logs_dirs, str(DATASET / "session_a"), "--memory", str(out),
                    "--platforms", "xplorer-b,xplorer-c", "--jobs", jobs, "-q")  # fmt: skip
        assert r.returncode == 0, r.stderr
        outs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert outs[0] == outs[1] and len(outs[0]) >= 5
    assert small_units


def test_cli_rejects_zero_jobs() -> None:
    r = run_cli("validate", str(DATASET / "session_c"), "--jobs", "0")
    assert r.returncode == 2 and "--jobs 0" in r.stderr


def _synthetic(root: Path) -> list[Path]:
    """Two fleets logging at the same times (so time order interleaves files of different
    units), uneven file sizes, and one session continued in a second file (a rotated log)."""
    from bench.synth import write_synthetic_logs

    paths = write_synthetic_logs(root / "fleet_a", 240, seed=3, files=24, uneven=True)
    paths += write_synthetic_logs(root / "fleet_b", 120, seed=4, files=12, uneven=True)
    lines = paths[0].read_bytes().splitlines(keepends=True)
    head, tail = lines[: len(lines) // 2], lines[len(lines) // 2 :]
    paths[0].write_bytes(b"".join(head))
    rotated = paths[0].with_name(paths[0].stem + "_part2.jsonl")
    rotated.write_bytes(b"".join(lines[:2] + tail))  # session_start + startup again, then the rest
    return [*paths, rotated]


def test_parallel_extract_equals_one_process_on_synthetic_fleets(
    small_units: list[int], tmp_path: Path
) -> None:
    from sasctl.env import default_env
    from sasctl.extract import ExtractOptions, run_extract

    _synthetic(tmp_path / "logs")
    env = default_env()
    opts = ExtractOptions(env.policy.promotion, ("xplorer-b", "xplorer-c"))
    outs = []
    for jobs in (1, 2):
        out = tmp_path / f"mem{jobs}"
        done = run_extract([tmp_path / "logs"], out, env, opts, jobs=jobs)
        assert done.decisions == 360
        outs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert outs[0] == outs[1]
    assert small_units and min(small_units) > 2
    one = read_logs([tmp_path / "logs"], jobs=1)
    two = read_logs([tmp_path / "logs"], jobs=2)
    assert_frame_equal(one.decisions, two.decisions)
    assert one.issues == two.issues


def test_jobs_is_a_config_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SASCTL_JOBS", "0")
    r = run_cli("validate", str(DATASET / "session_c"))
    assert r.returncode == 2 and "--jobs (from SASCTL_JOBS) 0" in r.stderr
    monkeypatch.setenv("SASCTL_JOBS", "1")
    assert run_cli("validate", str(DATASET / "session_c")).returncode == 0
