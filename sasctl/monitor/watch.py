"""Wait for something to change under a directory: inotify on Linux (via ctypes), else a poll.

The monitor rescans only when woken: by an inotify event (modify, create, move, delete) on the
directory tree, or, where inotify is unavailable (macOS, some network file systems), after a
fixed interval. Either way there is no busy loop: one wake-up per batch of writes at most, and a
bounded rescan interval as a safety net.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import select
import struct
import sys
import threading
from pathlib import Path
from typing import Protocol

IN_MODIFY = 0x00000002
IN_ATTRIB = 0x00000004
IN_CLOSE_WRITE = 0x00000008
IN_MOVED_FROM = 0x00000040
IN_MOVED_TO = 0x00000080
IN_CREATE = 0x00000100
IN_DELETE = 0x00000200
IN_DELETE_SELF = 0x00000400
IN_ISDIR = 0x40000000
MASK = (
    IN_MODIFY | IN_ATTRIB | IN_CLOSE_WRITE | IN_MOVED_FROM | IN_MOVED_TO | IN_CREATE | IN_DELETE
    | IN_DELETE_SELF
)  # fmt: skip
_EVENT = struct.Struct("iIII")  # struct inotify_event: wd, mask, cookie, len (then the name)


class Waiter(Protocol):
    """Blocks until the tree may have changed, the timeout passes, or `wake()` is called."""

    kind: str

    def wait(self, timeout: float) -> None: ...

    def wake(self) -> None: ...

    def close(self) -> None: ...


class PollWaiter:
    """No change notification: sleep the interval (interruptible by `wake`)."""

    kind = "poll"

    def __init__(self, interval: float) -> None:
        self.interval = interval
        self._woken = threading.Event()

    def wait(self, timeout: float) -> None:
        """Sleep min(interval, timeout) seconds, or until woken."""
        self._woken.wait(min(self.interval, timeout))
        self._woken.clear()

    def wake(self) -> None:
        """End the current wait now (stop requests)."""
        self._woken.set()

    def close(self) -> None:
        """Nothing to release."""


class InotifyWaiter:
    """inotify(7) on every directory of the tree; new subdirectories are watched as they appear."""

    kind = "inotify"

    def __init__(self, root: Path, interval: float) -> None:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        self._add = libc.inotify_add_watch
        self._add.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_uint32]
        fd = libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        if fd < 0:
            raise OSError(ctypes.get_errno(), "inotify_init1 failed")
        self.fd = fd
        self.interval = interval
        self._dirs: dict[int, Path] = {}
        self._pipe_r, self._pipe_w = os.pipe()  # `wake` from another thread
        for d in (root, *(p for p in sorted(root.rglob("*")) if p.is_dir())):
            self._watch(d)

    def _watch(self, directory: Path) -> None:
        wd = self._add(self.fd, os.fsencode(directory), MASK)
        if wd >= 0:
            self._dirs[wd] = directory

    def wait(self, timeout: float) -> None:
        """Block until an event arrives, `wake()` is called, or the (bounded) timeout passes."""
        ready, _, _ = select.select([self.fd, self._pipe_r], [], [], min(self.interval, timeout))
        if self._pipe_r in ready:
            os.read(self._pipe_r, 4096)
        if self.fd in ready:
            self._drain()

    def _drain(self) -> None:
        while True:
            try:
                blob = os.read(self.fd, 65536)
            except BlockingIOError:
                return
            at = 0
            while at + _EVENT.size <= len(blob):
                wd, mask, _, size = _EVENT.unpack_from(blob, at)
                name = blob[at + _EVENT.size : at + _EVENT.size + size].rstrip(b"\0")
                at += _EVENT.size + size
                parent = self._dirs.get(wd)
                if parent is not None and mask & IN_ISDIR and mask & (IN_CREATE | IN_MOVED_TO):
                    new = parent / os.fsdecode(name)
                    for d in (new, *(p for p in sorted(new.rglob("*")) if p.is_dir())):
                        self._watch(d)

    def wake(self) -> None:
        """End the current wait now (stop requests)."""
        os.write(self._pipe_w, b"x")

    def close(self) -> None:
        """Release the inotify descriptor and the wake pipe."""
        for fd in (self.fd, self._pipe_r, self._pipe_w):
            os.close(fd)


def open_waiter(root: Path, interval: float, use_inotify: bool = True) -> Waiter:
    """inotify when the platform has it, else a poll every `interval` seconds."""
    if use_inotify and sys.platform.startswith("linux"):
        try:
            # Events do the work; the timeout is only a safety net against a missed event.
            return InotifyWaiter(root if root.is_dir() else root.parent, max(interval, 5.0))
        except (OSError, AttributeError):
            pass  # no inotify (seccomp, old kernel): fall back to polling
    return PollWaiter(interval)
