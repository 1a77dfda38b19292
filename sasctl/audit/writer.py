"""The audit writer [L]: one new file per run; every record appended, flushed and fsynced.

A record is one `write(2)` of a complete line followed by `fsync`, so a process killed with
SIGKILL loses at most the line it was writing and the reader reports that line as a truncated
last line (a warning, not an error). The file is created with O_EXCL, so two processes can never
share one, even when they start in the same second with the same platform id.
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Any

from sasctl.audit.loggable import loggable
from sasctl.errors import UsageError
from sasctl.fileio import dumps_canonical, inside, slug

MAX_NAME_ATTEMPTS = 1000


def _fsync_dir(directory: Path) -> None:
    # The new directory entry must survive a crash too, not only the file's bytes.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


class AuditWriter:
    """An open audit log: `append(record)` returns once the line is on disk."""

    def __init__(self, path: Path, fd: int, session_id: str, durable: bool = True) -> None:
        self.path = path
        self.session_id = session_id
        self._fd: int | None = fd
        self.records = 0
        # Only the benchmark turns this off, to measure what fsync costs against a baseline.
        self.durable = durable

    @classmethod
    def create(cls, logs_dir: Path, platform_id: str, started: float | None = None) -> AuditWriter:
        """Create `audit_<YYYYmmdd_HHMMSS>_<platform>[_<n>].jsonl` in `logs_dir`, exclusively."""
        try:
            logs_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(
                f"{logs_dir}: cannot create the logs directory ({exc.strerror})"
            ) from None
        stamp = time.strftime("%Y%m%d_%H%M%S", time.localtime(started or time.time()))
        base = f"{stamp}_{platform_id}"
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND | getattr(os, "O_CLOEXEC", 0)
        for n in range(1, MAX_NAME_ATTEMPTS + 1):
            session_id = base if n == 1 else f"{base}_{n}"
            path = inside(logs_dir, f"audit_{slug(session_id)}.jsonl")
            try:
                fd = os.open(path, flags, 0o644)
            except FileExistsError:
                continue
            except OSError as exc:
                raise UsageError(f"{path}: cannot create the audit log ({exc.strerror})") from None
            _fsync_dir(logs_dir)
            return cls(path, fd, session_id)
        raise UsageError(f"{logs_dir}: {MAX_NAME_ATTEMPTS} audit logs named {base}* already exist")

    def append(self, record: dict[str, Any]) -> None:
        """Write one record as one line, then fsync: durable before the next action."""
        if self._fd is None:
            raise ValueError(f"{self.path}: audit log already closed")
        # Every record is written, whatever it holds: values JSON cannot carry are replaced
        # and named in `_unrepresentable` (a walk costs microseconds; the fsync, milliseconds).
        clean, changed = loggable(record)
        if changed:
            clean["_unrepresentable"] = changed
        data = memoryview(dumps_canonical(clean) + b"\n")
        try:
            while data:
                n = os.write(self._fd, data)
                data = data[n:]
            if self.durable:
                os.fsync(self._fd)
        except OSError as exc:
            raise UsageError(f"{self.path}: cannot write the audit log ({exc.strerror})") from None
        self.records += 1

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.close(self._fd)
            self._fd = None

    def __enter__(self) -> AuditWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
