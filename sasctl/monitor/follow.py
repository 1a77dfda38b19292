"""Follow growing audit logs: new files, appended lines, torn last lines, rotation, truncation.

Each `poll()` reads what was appended since the last one and yields the complete lines, decoded
by the audit reader's own line decoder (`sasctl.audit.lines.decode_line`). A last line without
its newline is held back until the rest arrives (the writer's one `write(2)` per record can be
observed half done); `finish()` reports a tail that never completed as the reader does, a
truncated last line. A path whose inode changes (rotated: renamed away, a new file created) is
drained from the old descriptor first, then read afresh; a file that shrinks (truncated in
place) is read again from the start. JSONL files whose first record has no `_type` (memory
files) are passed over, as `sasctl validate` does.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from sasctl.audit.lines import Issue, Record, decode_line

CHUNK = 1 << 20


@dataclass(frozen=True, slots=True)
class Rotated:
    """A followed path now names another file (rotated) or was cut back (truncated)."""

    file: str
    how: str  # "rotated" | "truncated" | "removed"


Item = Record | Issue | Rotated


@dataclass
class _Followed:
    path: Path
    name: str
    fd: int
    ino: int
    offset: int = 0
    line: int = 0
    tail: bytes = b""
    audit: bool | None = None  # unknown until the first record

    def read(self) -> Iterator[Record | Issue]:
        """The complete lines appended since the last read."""
        while True:
            blob = os.pread(self.fd, CHUNK, self.offset)
            if not blob:
                return
            self.offset += len(blob)
            data = self.tail + blob
            *lines, self.tail = data.split(b"\n")
            for raw in lines:
                yield from self._decode(raw, torn=False)

    def flush(self) -> Iterator[Record | Issue]:
        """The held-back tail as a torn last line (the file will not grow any more)."""
        if self.tail:
            raw, self.tail = self.tail, b""
            yield from self._decode(raw, torn=True)

    def _decode(self, raw: bytes, torn: bool) -> Iterator[Record | Issue]:
        self.line += 1
        item = decode_line(self.name, self.line, raw, torn=torn)
        if self.audit is None and isinstance(item, Record):
            self.audit = "_type" in item.data
        if self.audit is not False:
            yield item


class Follower:
    """The audit logs under one directory (or one file), read incrementally."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self._files: dict[Path, _Followed] = {}

    @property
    def count(self) -> int:
        """How many files are being followed."""
        return sum(1 for f in self._files.values() if f.audit is not False)

    def _paths(self) -> list[Path]:
        if self.root.is_file():
            return [self.root]
        return [p for p in sorted(self.root.rglob("*.jsonl")) if p.is_file()]

    def _name(self, path: Path) -> str:
        if self.root.is_file():
            return path.name
        return path.relative_to(self.root).as_posix()

    def poll(self) -> list[Item]:
        """Everything that arrived since the last poll, file by file in path order."""
        out: list[Item] = []
        present = self._paths()
        for path in sorted(set(self._files) - set(present)):
            gone = self._files.pop(path)
            out.extend(gone.read())
            out.extend(gone.flush())
            os.close(gone.fd)
            if gone.audit is not False:
                out.append(Rotated(gone.name, "removed"))
        for path in present:
            f: _Followed | None = self._files.get(path)
            try:
                st = os.stat(path)
            except FileNotFoundError:
                continue
            if f is not None and st.st_ino != f.ino:
                out.extend(f.read())
                out.extend(f.flush())
                os.close(f.fd)
                if f.audit is not False:
                    out.append(Rotated(f.name, "rotated"))
                f = None
            if f is None:
                f = self._open(path)
                if f is None:
                    continue
            elif st.st_size < f.offset:
                f.offset, f.line, f.tail, f.audit = 0, 0, b"", None
                out.append(Rotated(f.name, "truncated"))
            out.extend(f.read())
        return out

    def _open(self, path: Path) -> _Followed | None:
        try:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
        except OSError:
            return None
        f = _Followed(path, self._name(path), fd, os.fstat(fd).st_ino)
        self._files[path] = f
        return f

    def unfinished(self) -> list[tuple[str, int]]:
        """(file, bytes) of every last line still waiting for its newline (a writer mid-record,
        or one that crashed there: the live view shows them, `--once` reports them)."""
        return [(f.name, len(f.tail)) for _, f in sorted(self._files.items()) if f.tail]

    def finish(self) -> list[Item]:
        """Tails that never got their newline, reported as truncated last lines."""
        out: list[Item] = []
        for path in sorted(self._files):
            out.extend(self._files[path].flush())
        return out

    def close(self) -> None:
        """Close every descriptor."""
        for f in self._files.values():
            os.close(f.fd)
        self._files.clear()
