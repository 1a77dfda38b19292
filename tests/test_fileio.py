"""Atomic writes: temporary file + rename, with the mode a plain open() would give."""

from __future__ import annotations

import os
from pathlib import Path

from sasctl.fileio import write_atomic


def test_atomic_writes_get_the_umask_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        write_atomic(tmp_path / "out.json", b"{}")
    finally:
        os.umask(old)
    assert (tmp_path / "out.json").stat().st_mode & 0o777 == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]
