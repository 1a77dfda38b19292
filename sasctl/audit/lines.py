"""Split an audit log into JSON objects, reporting (never raising on) every unreadable line."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import orjson

KNOWN_TYPES = frozenset({"session_start", "navigator_startup", "decision", "shutdown"})


@dataclass(frozen=True, slots=True)
class Record:
    """One parsed line: where it came from and the object it holds."""

    file: str
    line: int
    data: dict[str, Any]


@dataclass(frozen=True, slots=True)
class Issue:
    """A line or file the reader could not take as a record; `error` ones make a log invalid."""

    file: str
    line: int | None
    kind: str
    message: str
    error: bool

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (`validate --format json`)."""
        return {"file": self.file, "line": self.line, "kind": self.kind, "message": self.message}

    def __str__(self) -> str:
        where = self.file if self.line is None else f"{self.file}:{self.line}"
        return f"{where}: {self.message}"


def read_lines(path: Path) -> Iterator[Record | Issue]:
    """Yield a Record per JSON-object line and an Issue per line that is not one."""
    split = split_lines(path)
    if isinstance(split, Issue):
        yield split
        return
    name, last = str(path), len(split.lines)
    for no, raw in enumerate(split.lines, 1):
        yield decode_line(name, no, raw, torn=no == last and split.torn)


@dataclass(frozen=True, slots=True)
class Lines:
    """A file's bytes and its lines without their newlines; `torn`: the last has none."""

    blob: bytes
    lines: list[bytes]
    torn: bool


def split_lines(path: Path) -> Lines | Issue:
    """The file cut into lines, or the Issue that it cannot be read or holds nothing."""
    name = str(path)
    try:
        blob = path.read_bytes()
    except OSError as exc:
        what = "directory" if path.is_dir() else "file"
        return Issue(name, None, "unreadable_file", f"cannot read {what} ({exc.strerror})", True)
    if not blob.strip():
        return Issue(name, None, "empty_file", "file holds no records", False)
    lines = blob.split(b"\n")
    ends_clean = blob.endswith(b"\n")
    if ends_clean:
        lines.pop()
    return Lines(blob, lines, not ends_clean)


def decode_line(name: str, no: int, raw: bytes, *, torn: bool = False) -> Record | Issue:
    """One line (without its newline) as a Record, or the Issue that says why it is not one.

    `torn`: the line is the file's last and has no newline, so a failed parse is a write cut
    short (a warning), not corruption. The live monitor decodes complete lines with this too.
    """
    if not raw.strip():
        return Issue(name, no, "blank_line", "blank line skipped", False)
    try:
        obj = orjson.loads(raw)
    except orjson.JSONDecodeError as exc:
        if torn:
            return Issue(
                name,
                no,
                "truncated_line",
                "truncated last line (a write interrupted mid-record?) skipped",
                False,
            )
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError as uexc:
            return Issue(
                name, no, "invalid_utf8", f"invalid UTF-8 at byte {uexc.start} of the line", True
            )
        return Issue(name, no, "invalid_json", f"not valid JSON ({exc.msg})", True)
    if not isinstance(obj, dict):
        return Issue(
            name, no, "not_an_object", f"line is a JSON {type(obj).__name__}, not an object", True
        )
    return Record(name, no, obj)
