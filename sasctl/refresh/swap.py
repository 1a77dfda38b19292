"""Replace a directory by a fully built sibling so that an interruption leaves one or the other.

On Linux `renameat2(RENAME_EXCHANGE)` swaps the two names in one atomic step. Elsewhere (or on a
filesystem without it) two renames are used, rolled back if the second fails; only a hard kill
between those two renames can leave the old directory under its temporary name.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from sasctl.errors import SasctlError

AT_FDCWD = -100
RENAME_EXCHANGE = 2
STAGING = ".refresh-"
RETIRED = ".retired-"
LOCK = ".lock"


def _exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two paths; False when the platform cannot."""
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    res = fn(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE)
    if res == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EXDEV):
        return False
    raise OSError(err, os.strerror(err), str(a))


def staging_dir(target: Path) -> Path:
    """A new, empty sibling directory to build the replacement of `target` in.

    It gets the permissions of `target` (or the umask's default), not mkdtemp's 0700, so the
    swap does not change who can read the memory directory.
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}{STAGING}", dir=target.parent))
    if target.is_dir():
        mode = stat.S_IMODE(target.stat().st_mode)
    else:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o777 & ~umask
    stage.chmod(mode)
    return stage


class Busy(SasctlError):
    """Another process holds the refresh lock of this memory directory."""


@contextlib.contextmanager
def refresh_lock(target: Path) -> Iterator[None]:
    """Hold an exclusive lock on `target`'s refresh for the duration (released on any exit,
    including SIGKILL: it is an flock on a sibling file, which the kernel drops with the
    process). A second refresh of the same directory fails at once instead of deleting the
    first one's staging directory as a leftover."""
    target.parent.mkdir(parents=True, exist_ok=True)
    lock = target.with_name(f".{target.name}{LOCK}")
    fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise Busy(
                f"{target}: another `sasctl refresh` of this memory directory is running "
                f"(lock {lock}); memory left unchanged, try again when it has finished"
            ) from None
        yield
    finally:
        os.close(fd)


def leftovers(target: Path) -> list[Path]:
    """Staging or retired siblings of `target` left by an interrupted earlier run."""
    if not target.parent.is_dir():
        return []
    prefixes = (f".{target.name}{STAGING}", f".{target.name}{RETIRED}")
    return sorted(p for p in target.parent.iterdir() if p.name.startswith(prefixes))


def swap_dirs(new: Path, target: Path) -> None:
    """Put the directory `new` in place of `target` (which may not exist yet); `new` is consumed."""
    if not target.exists():
        os.rename(new, target)
        return
    if _exchange(new, target):
        shutil.rmtree(new)  # `new` now holds the previous contents
        return
    retired = new.with_name(new.name.replace(STAGING, RETIRED))
    os.rename(target, retired)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(retired, target)
        raise
    with contextlib.suppress(OSError):
        shutil.rmtree(retired)
