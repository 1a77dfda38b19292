"""Find audit logs: files, directories (recursively) and glob patterns."""

from __future__ import annotations

import glob
import os
from collections.abc import Iterable
from pathlib import Path

import orjson

from sasctl.errors import UsageError


def looks_like_audit_log(path: Path) -> bool:
    """False only for a file whose first line is a JSON object without `_type` (M1-M5, ledgers)."""
    try:
        with path.open("rb") as fh:
            first = fh.readline(1 << 20)
            while first and not first.strip():
                first = fh.readline(1 << 20)
    except OSError:
        return True
    try:
        obj = orjson.loads(first)
    except orjson.JSONDecodeError:
        return True
    return not (isinstance(obj, dict) and "_type" not in obj)


def _under(directory: Path) -> list[Path]:
    """Audit logs below `directory`, plus every subdirectory that could not be listed.

    `Path.rglob` passes over a directory it cannot read without a word; here such a directory
    is returned like a log, so that reading it fails where every unreadable input is reported
    (an `unreadable_file` error naming it) instead of its logs silently going missing.
    """
    found: list[Path] = []
    unreadable: list[Path] = []

    def refused(err: OSError) -> None:
        if err.filename is not None:
            unreadable.append(Path(err.filename))

    for root, dirs, files in os.walk(directory, onerror=refused):
        dirs.sort()
        for name in files:
            f = Path(root) / name
            if name.endswith(".jsonl") and f.is_file() and looks_like_audit_log(f):
                found.append(f)
    return sorted(found + unreadable)


def discover(paths: Iterable[str | Path]) -> list[Path]:
    """Audit logs under the given paths, sorted, de-duplicated; a missing path is an error.

    A file named explicitly is always taken; inside directories, JSONL files whose records carry
    no `_type` (memory files M1-M5, refresh ledgers) are not audit logs and are passed over.
    """
    found: dict[Path, None] = {}
    paths = list(paths)
    for raw in paths:
        text = str(raw)
        p = Path(text)
        if p.is_file():
            found[p] = None
        elif p.is_dir():
            found.update((f, None) for f in _under(p))
        elif glob.has_magic(text):
            hits = sorted(Path(h) for h in glob.glob(text, recursive=True))
            if not hits:
                raise UsageError(f"{text}: the pattern matches no file")
            for h in hits:
                if h.is_dir():
                    found.update((f, None) for f in _under(h))
                elif h.is_file():
                    found[h] = None
        else:
            raise UsageError(f"{text}: no such file or directory")
    if not found:
        named = ", ".join(str(p) for p in paths)
        raise UsageError(f"{named}: no audit logs found (JSONL files of session/decision records)")
    return sorted(found)
