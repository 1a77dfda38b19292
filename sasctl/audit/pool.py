"""Work over many log files on several cores: a process pool whose results come back in order.

Reading and validating are CPU-bound Python and Arrow work on independent files, so the files
are cut into units of consecutive files (`units`, balanced by bytes) and each unit goes to a
worker process. `ordered_map` yields the units' results in input order whatever the scheduling,
so a caller that concatenates them gets byte-identical output with 1 or N jobs. `jobs=1` (and
any input too small to repay starting workers) runs in this process.

Workers are started by `forkserver` where it exists (one fresh interpreter that imports the
worker module once, then forks a worker per job), never by a bare `fork` of this process:
polars' thread pool may already be running here, and forking it can deadlock the child.
"""

from __future__ import annotations

import contextlib
import fcntl
import multiprocessing as mp
import os
import pickle
import shutil
import tempfile
import threading
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from sasctl.audit.timeline import mark
from sasctl.errors import UsageError, opt

T = TypeVar("T")
R = TypeVar("R")

# Below this much input the pool's start-up (a fresh interpreter importing polars and pyarrow,
# ~0.5 s of CPU) costs more than the second core saves.
POOL_MIN_BYTES = 48 << 20
MAX_JOBS = 256
MIN_UNIT_BYTES = 1 << 20  # smaller units cost more in messages than they gain in balance
# Beyond ~8-16 MB a unit is read no cheaper per byte (64 files of a fleet log: 0.81 CPU-s in
# units of 13 MB, 0.87 in units of 51 MB, 1.58 in units of 1.6 MB), while the last units decide
# how long one core waits for the other at the end (a 32 MB unit: ~0.3 s).
UNIT_BYTES = 12 << 20
WORKER_ENV = "sasctl.audit.workerenv"  # imported by the worker server before anything else


def default_jobs() -> int:
    """The cores this process may run on (the default of `--jobs`)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def check_jobs(jobs: int | None) -> int:
    """`jobs`, or the core count for None; a UsageError naming the option when out of range."""
    if jobs is None:
        return default_jobs()
    if not 1 <= jobs <= MAX_JOBS:
        raise UsageError(f"{opt('jobs')} {jobs}: give a number of processes from 1 to {MAX_JOBS}")
    return jobs


def units(files: Sequence[Path], jobs: int, most: int) -> list[list[Path]]:
    """Consecutive runs of `files`, each about 1/(4*jobs) of the bytes and at most `most` (and
    UNIT_BYTES) bytes.

    Four units per job keep both cores busy to the end when files differ in size; the cap keeps
    each unit's memory (its bytes and frames) bounded whatever the input.
    """
    sizes = [_size(f) for f in files]
    target = max(MIN_UNIT_BYTES, min(most, UNIT_BYTES, sum(sizes) // (4 * max(1, jobs)) + 1))
    out: list[list[Path]] = []
    run: list[Path] = []
    held = 0
    for f, n in zip(files, sizes, strict=True):
        run.append(f)
        held += n
        if held >= target:
            out.append(run)
            run, held = [], 0
    if run:
        out.append(run)
    return out


def total_bytes(files: Sequence[Path]) -> int:
    """The summed size of `files` (unreadable ones count 0)."""
    return sum(_size(f) for f in files)


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0  # the worker reports the unreadable file where it reads it


def _context(modules: list[str]) -> mp.context.BaseContext:
    """Workers forked from a server that has imported `modules` once (so workers inherit what
    importing them prepared), after WORKER_ENV (polars runs one thread in a worker)."""
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload([WORKER_ENV, *modules])
        return ctx
    return mp.get_context("spawn")


def prestart(modules: Sequence[str]) -> bool:
    """Start the worker server now, importing `modules` (what `ordered_map` of a function of
    one of them will ask for), so that its imports run beside this process's own instead of
    after them. Returns whether a server was started (False where there is no forkserver).

    The server serves the pool that `ordered_map` starts later (its preload is the same list);
    if no pool starts, it does nothing and ends with this process.
    """
    if "forkserver" not in mp.get_all_start_methods():
        return False
    from multiprocessing import forkserver

    _context(list(modules))
    forkserver.ensure_running()  # spawns the server; its imports run while this one goes on
    mark("worker server started")
    return True


class _Starter:
    """`work` (submitting the first items to a pool) on a thread of its own, started now."""

    def __init__(self, work: Callable[[], object]) -> None:
        self._failed: list[BaseException] = []

        def run() -> None:
            try:
                work()
            except BaseException as exc:  # re-raised by join, in the caller's thread
                self._failed.append(exc)

        self._thread = threading.Thread(target=run, name="sasctl-pool-start", daemon=True)
        self._thread.start()

    def alive(self) -> bool:
        """Still submitting."""
        return self._thread.is_alive()

    def join(self) -> None:
        """Wait for the thread; raise what it raised."""
        self._thread.join()
        if self._failed:
            raise self._failed[0]


@dataclass(frozen=True)
class Codec(Generic[R]):
    """How a worker's result crosses to this process when pickling it would cost more: `pack`
    runs in the worker on `fn`'s result, `unpack` here on what it returned (both module-level
    functions). Results computed in this process are used as they are."""

    pack: Callable[[R], Any]
    unpack: Callable[[Any], R]


# A worker's result at least this big is written to a file of the run's `_Drop` instead of
# the result pipe (see `_Drop`).
SHIP_BYTES = 256 << 10


class _Drop:
    """A directory (in /dev/shm where there is one: memory, not disk) where workers leave their
    big results as files and this process picks them up; removed with what is left in it.

    Through the pool's pipe, a worker's 8 MB result crosses 64 KB at a time, each chunk read by
    a thread of this process that must first get the GIL from the reading here: the worker sat
    idle ~25 ms after each unit (14% of a 1M-decision read). A file is written at once, and read
    here with one call when the result is wanted.
    """

    PREFIX = "sasctl-pool-"
    LOCK = ".lock"

    def __init__(self) -> None:
        shm = Path("/dev/shm")
        where = shm if shm.is_dir() and os.access(shm, os.W_OK) else None
        base = Path(where or tempfile.gettempdir())
        _sweep(base, self.PREFIX, self.LOCK)
        self.root = tempfile.mkdtemp(prefix=f"{self.PREFIX}{os.getpid()}-", dir=base)
        # Held for the drop's life; the kernel lets go of it however this process ends.
        self._lock = os.open(os.path.join(self.root, self.LOCK), os.O_CREAT | os.O_RDWR, 0o600)
        fcntl.flock(self._lock, fcntl.LOCK_EX)

    def close(self) -> None:
        """Remove the directory and any result not picked up (a failed or abandoned run)."""
        shutil.rmtree(self.root, ignore_errors=True)
        if self._lock >= 0:  # a second close is a no-op
            os.close(self._lock)
            self._lock = -1


def _sweep(base: Path, prefix: str, lock: str) -> None:
    """Remove the drops of runs that are gone (killed before their `close`): memory in /dev/shm
    that nothing else would give back before a reboot. A live run holds its drop's lock; a lock
    works across PID namespaces sharing /dev/shm, where a pid in the name would not say who is
    alive. A drop with no lock file yet (a run between making it and locking it) is left."""
    for old in base.glob(f"{prefix}*"):
        try:
            fd = os.open(old / lock, os.O_RDWR)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # held: its run is alive
            continue
        else:
            shutil.rmtree(old, ignore_errors=True)
        finally:
            os.close(fd)


@dataclass(frozen=True)
class _Shipped:
    """A result left as a file (`_ship`) for `_land`."""

    path: str


def _ship(result: Any, root: str) -> Any:
    """`result`, or for a big one a `_Shipped` file of it under `root`."""
    data = pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)
    if len(data) < SHIP_BYTES:
        return result
    path = None
    try:
        fd, path = tempfile.mkstemp(prefix="unit-", dir=root)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
    except OSError:  # a full or small /dev/shm (a container's is 64 MB): the pipe, as before
        if path is not None:
            with contextlib.suppress(OSError):
                os.unlink(path)
        return result
    return _Shipped(path)


def _land(got: Any) -> Any:
    """What the worker returned, read back (and its file removed) if it was shipped."""
    if not isinstance(got, _Shipped):
        return got
    try:
        with open(got.path, "rb") as fh:
            data = fh.read()
    finally:
        os.unlink(got.path)
    return pickle.loads(data)


@dataclass(frozen=True)
class _Packed(Generic[T, R]):
    """`fn` then `pack`, as one picklable callable for the workers; a big result is shipped
    under `drop` (see `_Drop`)."""

    fn: Callable[[T], R]
    pack: Callable[[R], Any]
    drop: str

    def __call__(self, item: T, index: int = -1) -> Any:
        mark(f"unit {index} start")
        out = _ship(self.pack(self.fn(item)), self.drop)
        mark(f"unit {index} done")
        return out


def _here(fn: Callable[[T], R], items: Sequence[T], index: int) -> R:
    """`fn(items[index])` in this process (marked on the timeline)."""
    mark(f"unit {index} start here")
    out = fn(items[index])
    mark(f"unit {index} done here")
    return out


def ordered_map(
    fn: Callable[[T], R],
    items: Sequence[T],
    jobs: int,
    preload: Sequence[str] = (),
    steal: bool = False,
    codec: Codec[R] | None = None,
) -> Iterator[R]:
    """`map(fn, items)` in order: the first item in this process, the rest on up to `jobs`
    worker processes (all here for 1 job or 1 item).

    The workers' server imports `fn`'s module and the `preload` modules before forking them.
    `fn` must be a module-level function and items and results picklable; as with any
    multiprocessing pool, a script that gets here must guard its top level with
    `if __name__ == "__main__":` (workers import the main module).

    `steal`: this process is one of the `jobs` (so `jobs - 1` workers start) and, whenever the
    next result is not ready, does the last item no worker has started itself, holding its
    result until its turn. Then no core idles while workers start (a second of imports on a
    busy machine) or when this process would only wait; the results are the same.

    `codec`: how the workers' results travel (see Codec); None pickles them.
    """
    if jobs <= 1 or len(items) <= 1:
        yield from map(fn, items)
        return
    drop = _Drop()
    try:
        remote = _Packed(fn, _same if codec is None else codec.pack, drop.root)
        decode: Callable[[Any], R] = _same if codec is None else codec.unpack

        def unpack(got: Any) -> R:
            return decode(_land(got))

        plan = _Plan(fn, remote, unpack, items, jobs, preload)
        yield from _stealing_map(plan) if steal else _plain_map(plan)
    finally:
        drop.close()  # after the pool has shut down: no worker writes into it any more


@dataclass(frozen=True)
class _Plan(Generic[T, R]):
    """One `ordered_map` over workers: `fn` here, `remote` there, `unpack` for their results."""

    fn: Callable[[T], R]
    remote: _Packed[T, R]
    unpack: Callable[[Any], R]
    items: Sequence[T]
    jobs: int
    preload: Sequence[str]


def _plain_map(plan: _Plan[T, R]) -> Iterator[R]:
    """`ordered_map(steal=False)`: the first item here, the rest on `jobs` workers."""
    fn, remote, unpack, items, jobs = plan.fn, plan.remote, plan.unpack, plan.items, plan.jobs
    ctx = _context([fn.__module__, *plan.preload])
    with ProcessPoolExecutor(max_workers=min(jobs, len(items) - 1), mp_context=ctx) as pool:
        # Starting a worker blocks until the server has imported its modules (~0.5 s): submit
        # from a thread, and meanwhile do the first item here instead of waiting.
        futures: list[Future[Any]] = []
        starter = _Starter(
            lambda: futures.extend(pool.submit(remote, items[j], j) for j in range(1, len(items)))
        )
        try:
            yield _here(fn, items, 0)
        finally:
            starter.join()
        for j, future in enumerate(futures, 1):
            got = unpack(future.result())
            mark(f"unit {j} received")
            yield got


def _same(result: Any) -> Any:
    return result


def _stealing_map(plan: _Plan[T, R]) -> Iterator[R]:
    """`ordered_map(steal=True)`: `jobs - 1` workers, kept at most two items ahead each, take
    items from the front; this process takes the rest from the back whenever the next result
    is not ready, and holds what it did until its turn."""
    fn, remote, unpack, items, jobs = plan.fn, plan.remote, plan.unpack, plan.items, plan.jobs
    ctx = _context([fn.__module__, *plan.preload])
    workers = min(jobs - 1, len(items) - 1)
    pending = deque(range(1, len(items)))
    futures: dict[int, Future[Any]] = {}
    here: dict[int, R] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:

        def top_up() -> None:
            busy = sum(not f.done() for f in futures.values())
            while pending and busy < 2 * workers:
                j = pending.popleft()
                futures[j] = pool.submit(remote, items[j], j)
                busy += 1

        # The first submit blocks while the server imports (a second on a busy machine), so
        # the first items go from a thread, and this process works from the back meanwhile:
        # the thread touches only `first` and `futures`, this process only `pending`.
        first = [pending.popleft() for _ in range(min(2 * workers, len(pending)))]
        starter = _Starter(
            lambda: futures.update({j: pool.submit(remote, items[j], j) for j in first})
        )
        try:
            yield _here(fn, items, 0)
            while starter.alive() and pending:
                j = pending.pop()
                here[j] = _here(fn, items, j)
        finally:
            starter.join()
        for i in range(1, len(items)):
            while i not in here:
                top_up()
                future = futures.get(i)
                if future is not None and (future.done() or not pending):
                    here[i] = unpack(future.result())
                    mark(f"unit {i} received")
                    del futures[i]
                else:  # item i, or one after it, is still queued here: do the last one
                    j = pending.pop()
                    here[j] = _here(fn, items, j)
            yield here.pop(i)
