"""The extract pipeline around the reader: the worker server started early (audit/warm.py) and
M5 written beside M1..M4 (extract/write.PendingM5) — same files, nothing replaced on failure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import polars as pl
import pytest

from sasctl.audit import pool, reader, warm
from sasctl.extract import ExtractOptions, MemoryFormat, run_extract
from sasctl.extract import run as run_mod
from sasctl.extract.write import PendingM5, write_memory
from tests.conftest import DATASET, run_cli

LOGS = DATASET / "session_a"


def test_likely_pooled_counts_bytes_under_files_and_directories(tmp_path: Path) -> None:
    (tmp_path / "d" / "e").mkdir(parents=True)
    (tmp_path / "d" / "a.jsonl").write_bytes(b"x" * 10)
    (tmp_path / "d" / "e" / "b.jsonl").write_bytes(b"x" * 20)
    (tmp_path / "c.jsonl").write_bytes(b"x" * 5)
    d, c = tmp_path / "d", tmp_path / "c.jsonl"
    assert warm.likely_pooled([d], least=30)
    assert not warm.likely_pooled([d], least=31)
    assert warm.likely_pooled([d, c], least=35)
    assert not warm.likely_pooled([tmp_path / "missing", "-", str(tmp_path / "*.jsonl")], least=1)


def test_start_readers_only_when_a_pool_will_read(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    started: list[list[str]] = []
    monkeypatch.setattr(warm, "prestart", lambda modules: started.append(list(modules)) or True)
    assert not warm.start_readers([LOGS], 2)  # the dataset's logs: far below POOL_MIN_BYTES
    assert not warm.start_readers([LOGS], 0)  # bad --jobs: the command reports it
    monkeypatch.setattr(warm, "likely_pooled", lambda paths: True)
    assert not warm.start_readers([LOGS], 1)
    assert warm.start_readers([LOGS], 2)
    assert started == [[warm.READER]]


def test_the_reader_workers_live_where_the_server_preloads() -> None:
    assert reader._read_unit.__module__ == warm.READER
    assert reader._spill_unit.__module__ == warm.READER


def _parent(_: int) -> int:
    return os.getppid()


def test_a_prestarted_server_forks_the_pool_workers() -> None:
    """The server `prestart` started is the one `ordered_map` forks its workers from."""
    from multiprocessing import forkserver

    if not pool.prestart([warm.READER]):
        pytest.skip("no forkserver on this platform")
    server = forkserver._forkserver._forkserver_pid  # type: ignore[attr-defined]
    got = list(pool.ordered_map(_parent, list(range(4)), 2))
    assert server in got[1:]


def test_cli_extract_starts_the_readers_first(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    calls: list[tuple[list[str], int | None]] = []
    monkeypatch.setattr(warm, "start_readers", lambda p, j: calls.append((list(p), j)) or False)
    r = run_cli("extract", str(LOGS), "--memory", str(tmp_path / "m"), "--jobs", "2", "-q")
    assert r.returncode == 0, r.stderr
    assert calls == [([str(LOGS)], 2)]


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def _decisions() -> pl.DataFrame:
    from sasctl.audit import scan_logs
    from sasctl.extract.frame import USED

    log = scan_logs([LOGS], columns=USED)
    assert log.in_memory is not None
    return log.in_memory


@pytest.mark.parametrize("fmt", list(MemoryFormat))
def test_pending_m5_commits_the_bytes_written_at_once(tmp_path: Path, fmt: MemoryFormat) -> None:
    from sasctl.audit import read_logs
    from sasctl.env import default_env
    from sasctl.extract import extract_memory

    env = default_env()
    memory = extract_memory(read_logs([LOGS]), env, ExtractOptions(env.policy.promotion))
    write_memory(memory, tmp_path / "at_once", fmt)
    frame = _decisions()
    pending = PendingM5(tmp_path / "pending", fmt, lambda: run_mod.tasks_of(frame))
    assert pending.rows().equals(memory.m5)
    write_memory(memory, tmp_path / "pending", fmt, pending)
    assert _snapshot(tmp_path / "pending") == _snapshot(tmp_path / "at_once")


def test_pending_m5_aborted_or_failed_replaces_nothing(tmp_path: Path) -> None:
    out = tmp_path / "m"
    out.mkdir()
    (out / "M5_task_history.jsonl").write_bytes(b"old\n")
    frame = _decisions()
    pending = PendingM5(out, MemoryFormat.jsonl, lambda: run_mod.tasks_of(frame))
    pending.rows()
    pending.abort()
    assert _snapshot(out) == {"M5_task_history.jsonl": b"old\n"}

    def broken() -> pl.DataFrame:
        raise pl.exceptions.ComputeError("boom")

    failed = PendingM5(out, MemoryFormat.jsonl, broken)
    with pytest.raises(pl.exceptions.ComputeError, match="boom"):
        failed.commit()
    assert _snapshot(out) == {"M5_task_history.jsonl": b"old\n"}
    fresh = tmp_path / "new" / "memory"
    PendingM5(fresh, MemoryFormat.jsonl, lambda: run_mod.tasks_of(frame)).abort()
    assert not fresh.exists()  # made for the temporary file only, and removed with it
    assert not (tmp_path / "new").exists()  # and so was its parent: nothing made is left


def test_a_failed_category_leaves_the_old_snapshot(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """M5 is written while M1..M4 are computed; if one of them fails, the snapshot that was
    there stays, byte for byte, with no temporary file left beside it."""
    from sasctl.env import default_env

    env = default_env()
    out = tmp_path / "m"
    run_extract([LOGS], out, env, ExtractOptions(env.policy.promotion))
    before = _snapshot(out)

    def broken(*_: Any) -> Any:
        raise RuntimeError("M3 failed")

    monkeypatch.setattr(run_mod, "extract_m3", broken)
    with pytest.raises(RuntimeError, match="M3 failed"):
        run_extract([DATASET / "session_c"], out, env, ExtractOptions(env.policy.promotion))
    assert _snapshot(out) == before


def test_flushing_syncs_while_the_block_writes_and_stops_after(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import threading

    from sasctl.extract import write as write_mod

    synced: list[int] = []
    twice = threading.Event()

    def fdatasync(fd: int) -> None:
        synced.append(fd)
        if len(synced) >= 2:
            twice.set()

    monkeypatch.setattr(write_mod, "FLUSH_EVERY_S", 0.001)
    monkeypatch.setattr(os, "fdatasync", fdatasync)
    with (tmp_path / "f").open("wb") as fh, write_mod.flushing(fh):
        fh.write(b"x")
        assert twice.wait(10)  # synced at least twice while the block runs
        fd = fh.fileno()
    after = len(synced)
    assert set(synced) == {fd}
    assert not any(t.name == "sasctl-flush" for t in threading.enumerate())
    assert len(synced) == after


def _big(x: int) -> tuple[int, bytes, int]:
    return x, bytes([x % 256]) * (pool.SHIP_BYTES + x), os.getpid()


@pytest.mark.parametrize("steal", [False, True])
def test_big_results_cross_as_files_and_none_is_left(
    monkeypatch: pytest.MonkeyPatch, steal: bool
) -> None:
    """Results over SHIP_BYTES come back through the run's drop directory, equal and in order;
    the directory is gone after the run, also when the caller stops early."""
    made: list[str] = []

    class Recorded(pool._Drop):
        def __init__(self) -> None:
            super().__init__()
            made.append(self.root)

    monkeypatch.setattr(pool, "_Drop", Recorded)
    items = list(range(8))
    got = list(pool.ordered_map(_big, items, 2, steal=steal))
    assert [(x, b) for x, b, _ in got] == [(x, bytes([x]) * (pool.SHIP_BYTES + x)) for x in items]
    assert any(p != os.getpid() for _, _, p in got)  # some came from a worker
    run = pool.ordered_map(_big, items, 2, steal=steal)
    next(run)
    run.close()  # abandoned with results in flight
    assert len(made) == 2 and not any(Path(d).exists() for d in made)


def test_shipping_keeps_small_results_inline(tmp_path: Path) -> None:
    small = {"a": [1, 2, 3]}
    assert pool._ship(small, str(tmp_path)) is small
    big = b"x" * pool.SHIP_BYTES
    shipped = pool._ship(big, str(tmp_path))
    assert isinstance(shipped, pool._Shipped) and Path(shipped.path).parent == tmp_path
    assert pool._land(shipped) == big and not any(tmp_path.iterdir())


def test_a_result_that_cannot_be_left_as_a_file_crosses_the_pipe(tmp_path: Path) -> None:
    """A full /dev/shm (or a vanished drop) costs speed, never the run: the result is inline."""
    big = b"x" * pool.SHIP_BYTES
    assert pool._ship(big, str(tmp_path / "gone")) is big


def test_a_full_drop_leaves_no_partial_file(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import errno
    import io

    class Full(io.BytesIO):
        def write(self, _: Any) -> int:
            raise OSError(errno.ENOSPC, "No space left on device")

    real = os.fdopen

    def fdopen(fd: int, *args: Any, **kw: Any) -> Any:
        os.close(fd)
        return Full()

    monkeypatch.setattr(os, "fdopen", fdopen)
    big = b"x" * pool.SHIP_BYTES
    assert pool._ship(big, str(tmp_path)) is big
    monkeypatch.setattr(os, "fdopen", real)
    assert not any(tmp_path.iterdir())


def test_a_killed_runs_drop_is_removed_by_the_next_run(tmp_path: Path) -> None:
    """A drop whose lock nobody holds (its run was killed) is swept; a live run's drop (its lock
    held, here by a child process) and a directory without a lock file are kept."""
    lock = pool._Drop.LOCK
    dead, live, bare = (tmp_path / f"{pool._Drop.PREFIX}{n}" for n in ("1-dead", "2-live", "3-x"))
    for d in (dead, live, bare):
        d.mkdir()
        (d / "unit-1").write_bytes(b"x")
    (dead / lock).touch()
    (live / lock).touch()
    hold = (
        "import fcntl, os, sys; fd = os.open(sys.argv[1], os.O_RDWR); "
        "fcntl.flock(fd, fcntl.LOCK_EX); print('held', flush=True); sys.stdin.read()"
    )
    with subprocess.Popen(
        [sys.executable, "-c", hold, str(live / lock)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    ) as holder:  # fmt: skip
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        pool._sweep(tmp_path, pool._Drop.PREFIX, lock)
        assert not dead.exists() and live.exists() and bare.exists()
        assert holder.stdin is not None
        holder.stdin.close()
    pool._sweep(tmp_path, pool._Drop.PREFIX, lock)  # the holder is gone: its drop goes too
    assert not live.exists() and bare.exists()
