"""Render a ValidationReport."""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

from sasctl.audit.reader import session_group
from sasctl.audit.validate import ValidationReport
from sasctl.render import Format, error, json_text, out, print_rows, warn

COLUMNS = ["file", "valid", "start", "startup", "decision", "shutdown", "errors", "warnings"]


def show_validation(report: ValidationReport, fmt: Format) -> None:
    """Per-file counts, every error and warning with file:line, and a summary."""
    if fmt is Format.json:
        out(json_text(report.as_dict()))
        return
    names = [f.file for f in report.files]
    base = os.path.commonpath([os.path.dirname(n) for n in names]) if len(names) > 1 else ""
    rows = [
        {
            "file": os.path.relpath(f.file, base) if base else f.file,
            "valid": "yes" if f.valid else "NO",
            "start": f.records.get("session_start", 0),
            "startup": f.records.get("navigator_startup", 0),
            "decision": f.records.get("decision", 0),
            "shutdown": f.records.get("shutdown", 0),
            "errors": len(f.errors),
            "warnings": len(f.warnings),
        }
        for f in report.files
    ]
    print_rows(rows, COLUMNS, fmt, title=f"audit logs under {base}" if base else "audit logs")
    for f in report.files:
        for e in f.errors:
            error(str(e))
        for w in f.warnings:
            warn(str(w))
    by_group: Counter[str] = Counter()
    for f in report.files:
        by_group[session_group(Path(f.file))] += f.records.get("decision", 0)
    if len(by_group) > 1:
        out("decisions by session: " + ", ".join(f"{g} {n}" for g, n in sorted(by_group.items())))
    total = ", ".join(f"{n} {k}" for k, n in sorted(report.records.items()))
    n_err = sum(len(f.errors) for f in report.files)
    n_warn = sum(len(f.warnings) for f in report.files)
    verdict = "valid" if report.valid else "INVALID"
    out(
        f"{len(report.files)} files, {total or 'no records'}: {verdict} "
        f"({n_err} errors, {n_warn} warnings)"
    )
