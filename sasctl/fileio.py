"""Atomic writes and canonical JSON: the two ways sasctl puts bytes on disk."""

from __future__ import annotations

import contextlib
import os
import stat
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

import orjson

from sasctl.errors import SasctlError, located


def dumps_canonical(obj: Any) -> bytes:
    """Serialise with sorted keys and no whitespace, so equal inputs give equal bytes."""
    return orjson.dumps(obj, option=orjson.OPT_SORT_KEYS)


def read_jsonl(
    path: Path, error: type[SasctlError], bad: str = "not valid JSON", missing: str = "no such file"
) -> list[tuple[int, Any]]:
    """(line number, value) of every non-blank JSONL line; a bad line raises `error` naming it."""
    try:
        blob = path.read_bytes()
    except FileNotFoundError:
        raise error(located(path, missing)) from None
    except OSError as exc:
        raise error(located(path, f"cannot read ({exc.strerror})")) from None
    out: list[tuple[int, Any]] = []
    for no, raw in enumerate(blob.splitlines(), 1):
        if not raw.strip():
            continue
        try:
            out.append((no, orjson.loads(raw)))
        except orjson.JSONDecodeError as exc:
            raise error(located(path, f"{bad} ({exc.msg})", no)) from None
    return out


def jsonl_bytes(records: Iterable[Any]) -> bytes:
    """One canonical JSON object per line, newline-terminated."""
    return b"".join(dumps_canonical(r) + b"\n" for r in records)


@contextlib.contextmanager
def atomic_open(path: Path) -> Iterator[IO[bytes]]:
    """Write to a temporary file beside `path`, fsync, then rename over it."""
    import tempfile  # imported on first write: most commands start without writing

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file 0600; an output should get the mode a plain open() would.
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: bytes) -> None:
    """Replace `path` with `data` atomically (temporary file + rename)."""
    with atomic_open(path) as fh:
        fh.write(data)


_SLUG_KEEP = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.")
MAX_SLUG = 64


def slug(text: str) -> str:
    """A file-name component made from data (a node name, an id): `[A-Za-z0-9_.-]`, no `..`.

    Anything else becomes `_`, so `../../tmp/x` is `.._.._tmp_x`, which cannot climb; a result
    that would be empty or only dots gets a `_` prefix.
    """
    out = "".join(c if c in _SLUG_KEEP else "_" for c in text[:MAX_SLUG])
    return out if out.strip(".") else "_" + out


def inside(base: Path, *parts: str) -> Path:
    """`base / parts...`, checked to stay inside `base` (symlinks resolved) before any write."""
    target = base.joinpath(*parts)
    root = base.resolve()
    if not target.resolve().is_relative_to(root):
        raise SasctlError(f"{target}: refusing to write outside {base}")
    return target


class InputRefused(Exception):
    """An input file `read_capped` will not read: not a regular file, or over its budget."""

    def __init__(self, reason: str, size: int | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.size = size  # the regular file's size, when it is over the budget


def read_capped(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most `limit` bytes; InputRefused otherwise.

    `st_size` is not trusted (a device or a growing file lies about it): at most `limit + 1`
    bytes are read. Opening never blocks (O_NONBLOCK: a FIFO without a writer would wait
    forever) and anything but a regular file is refused. OSError is left to the caller.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(path, flags)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputRefused("not a regular file")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(limit + 1)
    finally:
        os.close(fd)
    if len(data) > limit:
        size = max(info.st_size, len(data))
        raise InputRefused(f"{size} bytes, over the {limit} byte limit", size)
    return data


STDIN = "-"


@contextlib.contextmanager
def stdin_as_file(paths: Iterable[str]) -> Iterator[list[str]]:
    """`paths` with `-` replaced by a file holding stdin (readers may read a log twice).

    The copy is `stdin/stdin.jsonl` in a private temporary directory, so the session group
    (the folder name) is `stdin`, the same on every run; it is removed afterwards.
    """
    paths = list(paths)
    if STDIN not in paths:
        yield paths
        return
    import shutil
    import sys
    import tempfile

    with tempfile.TemporaryDirectory(prefix="sasctl-") as tmp:
        copy = Path(tmp) / "stdin" / "stdin.jsonl"
        copy.parent.mkdir()
        with copy.open("wb") as fh:
            shutil.copyfileobj(sys.stdin.buffer, fh)
        yield [str(copy) if p == STDIN else p for p in paths]
