"""The refresh ledger: one canonical JSON line per refresh, in the memory directory."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sasctl.errors import DigestError
from sasctl.fileio import dumps_canonical, read_jsonl, write_atomic


def read_ledger(path: Path) -> list[dict[str, Any]]:
    """Every entry of a ledger (none when it does not exist)."""
    if not path.is_file():
        return []
    return [entry for _, entry in read_jsonl(path, DigestError, "ledger line is not JSON")]


def append_entry(path: Path, entry: dict[str, Any]) -> None:
    """Append one entry (rewritten atomically, so a crash never leaves half a line)."""
    old = path.read_bytes() if path.is_file() else b""
    if old and not old.endswith(b"\n"):
        old += b"\n"
    write_atomic(path, old + dumps_canonical(entry) + b"\n")
