"""`sasctl validate`: every record of every log against the schema, plus reader issues."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sasctl.audit.discover import discover
from sasctl.audit.lines import Issue, decode_line, split_lines
from sasctl.audit.pool import check_jobs, ordered_map, total_bytes, units
from sasctl.audit.schema import violations
from sasctl.audit.textcheck import TextCheck
from sasctl.progress import track


@dataclass(frozen=True, slots=True)
class RecordError:
    """A record that breaks the schema, or a line that is no record at all."""

    file: str
    line: int | None
    pointer: str | None  # JSON pointer of a schema error; None for a line that is no record
    message: str
    kind: str = "schema"  # or the reader's issue kind: invalid_json, invalid_utf8, ...

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "file": self.file,
            "line": self.line,
            "pointer": self.pointer,
            "message": self.message,
        }

    def __str__(self) -> str:
        where = self.file if self.line is None else f"{self.file}:{self.line}"
        if self.pointer is None:
            return f"{where}: {self.message}"
        return f"{where}: {self.pointer or '/'}: {self.message}"


@dataclass
class FileReport:
    """What validation found in one file."""

    file: str
    records: Counter[str] = field(default_factory=Counter)
    errors: list[RecordError] = field(default_factory=list)
    warnings: list[Issue] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        """No invalid record and no unreadable line."""
        return not self.errors


@dataclass
class ValidationReport:
    """All files; `valid` is what the exit code reports."""

    files: list[FileReport]

    @property
    def valid(self) -> bool:
        """True when every file is valid."""
        return all(f.valid for f in self.files)

    @property
    def records(self) -> Counter[str]:
        """Record counts by type over all files."""
        total: Counter[str] = Counter()
        for f in self.files:
            total.update(f.records)
        return total

    def as_dict(self) -> dict[str, Any]:
        """The `--format json` object."""
        return {
            "valid": self.valid,
            "files": [
                {
                    "file": f.file,
                    "valid": f.valid,
                    "records": dict(sorted(f.records.items())),
                    "errors": len(f.errors),
                    "warnings": len(f.warnings),
                }
                for f in self.files
            ],
            "records": dict(sorted(self.records.items())),
            "errors": [e.as_dict() for f in self.files for e in f.errors],
            "warnings": [w.as_dict() for f in self.files for w in f.warnings],
        }


def validate_file(path: Path) -> FileReport:
    """Validate one log: schema errors per record, unreadable lines as errors, the rest warnings.

    A line the fast check vouches for (`textcheck`) is counted by its type and never parsed
    here; every other line goes through the reader's decoding and the reference validators,
    which find and word its errors.
    """
    report = FileReport(str(path))
    split = split_lines(path)
    if isinstance(split, Issue):
        _add_issue(report, split)
        return report
    check = TextCheck(split.blob)
    seen_startup = False
    last = len(split.lines)
    for no, raw in enumerate(split.lines, 1):
        kind = check.kind(raw)
        if kind is None:
            item = decode_line(report.file, no, raw, torn=no == last and split.torn)
            if isinstance(item, Issue):
                _add_issue(report, item)
                continue
            found = item.data.get("_type")
            kind = found if isinstance(found, str) else "?"
            for v in violations(item.data):
                report.errors.append(RecordError(report.file, no, v.pointer, v.message))
        report.records[kind] += 1
        if kind == "navigator_startup":
            seen_startup = True
        elif kind == "decision" and not seen_startup:
            report.warnings.append(
                Issue(
                    report.file,
                    no,
                    "decision_before_startup",
                    "decision before any navigator_startup record",
                    False,
                )
            )
    return report


def _add_issue(report: FileReport, item: Issue) -> None:
    if item.error:
        report.errors.append(RecordError(item.file, item.line, None, item.message, item.kind))
    else:
        report.warnings.append(item)


# The fast check costs ~15 µs a record (~10 ns a byte) on one core, and a worker's start (an
# interpreter importing this module and compiling the check) ~0.15 s: the second core pays for
# it from about 32 MB of logs.
POOL_MIN_BYTES = 32 << 20
UNIT_BYTES = 16 << 20


def _validate_unit(files: list[Path]) -> list[FileReport]:
    """One pool worker's share: consecutive files, each validated alone."""
    return [validate_file(f) for f in files]


def validate_paths(paths: Iterable[str | Path], jobs: int | None = 1) -> ValidationReport:
    """Validate every audit log under `paths` (files, directories, globs).

    `jobs` worker processes share the files (None: one per core); reports come back in file
    order, so the report is the same for any number.
    """
    jobs = check_jobs(jobs)
    files = discover(paths)
    if jobs > 1 and total_bytes(files) >= POOL_MIN_BYTES:
        parts = units(files, jobs, UNIT_BYTES)
    else:
        parts, jobs = [[f] for f in files], 1
    done: list[FileReport] = []
    reports = ordered_map(_validate_unit, parts, jobs, preload=["sasctl.audit.compiled"])
    for unit in track(
        reports, "validating audit logs", "files" if jobs == 1 else "batches of files",
        total=len(parts),
        records=lambda u: sum(sum(r.records.values()) for r in u),
    ):  # fmt: skip
        done += unit
    return ValidationReport(done)
