"""The audit writer: exclusive files, one fsynced line per record, clear errors."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import orjson
import pytest

from sasctl.audit.writer import AuditWriter
from sasctl.errors import UsageError

T0 = 1_776_944_141.0  # 2026-04-23, session B's first start


def test_file_name_session_id_and_exclusive_creation(tmp_path: Path) -> None:
    a = AuditWriter.create(tmp_path, "xplorer-b", T0)
    b = AuditWriter.create(tmp_path, "xplorer-b", T0)  # same second, same platform
    c = AuditWriter.create(tmp_path, "xplorer-c", T0)
    assert a.path.name.startswith("audit_20260423_") and a.path.name.endswith("_xplorer-b.jsonl")
    assert b.path.name == a.path.name.replace(".jsonl", "_2.jsonl")
    assert c.path.name.endswith("_xplorer-c.jsonl")
    assert len({a.path, b.path, c.path}) == 3
    assert a.session_id == a.path.stem.removeprefix("audit_")
    for w in (a, b, c):
        w.close()


def test_each_record_is_one_line_fsynced_before_append_returns(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    w = AuditWriter.create(tmp_path, "xplorer-b", T0)
    synced: list[int] = []
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        synced.append(os.fstat(fd).st_size)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    w.append({"_type": "session_start", "timestamp": T0, "session_id": "s"})
    w.append({"_type": "shutdown", "timestamp": T0, "platform_id": "xplorer-b", "reason": "é"})
    lines = w.path.read_bytes().split(b"\n")
    assert lines[-1] == b"" and len(lines) == 3
    assert [orjson.loads(x)["_type"] for x in lines[:2]] == ["session_start", "shutdown"]
    # fsync ran after each complete line was in the file.
    assert synced == [len(lines[0]) + 1, len(lines[0]) + len(lines[1]) + 2]
    assert w.records == 2
    w.close()
    w.close()  # idempotent
    with pytest.raises(ValueError, match="already closed"):
        w.append({"_type": "shutdown"})


def test_write_failure_is_one_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    w = AuditWriter.create(tmp_path, "xplorer-b", T0)

    def full(fd: int, data: object) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", full)
    with pytest.raises(UsageError, match=r"cannot write the audit log \(No space left on device\)"):
        w.append({"_type": "shutdown"})
    w.close()


def test_unusable_logs_directory(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(UsageError, match="cannot create the logs directory"):
        AuditWriter.create(blocker / "logs", "xplorer-b", T0)
