"""Render a ValidationReport."""

from __future__ import annotations

from sasctl.audit.validate import ValidationReport
from sasctl.render import Format, json_text, out, print_rows


def show_validation(report: ValidationReport, fmt: Format) -> None:
    """Per-file counts, every error and warning with file:line, and a summary."""
    if fmt is Format.json:
        out(json_text(report.as_dict()))
        return
    rows = [
        {
            "file": f.file,
            "valid": "yes" if f.valid else "NO",
            **{
                k: f.records.get(k, 0)
                for k in ("session_start", "navigator_startup", "decision", "shutdown")
            },
            "errors": len(f.errors),
            "warnings": len(f.warnings),
        }
        for f in report.files
    ]
    cols = [
        "file",
        "valid",
        "session_start",
        "navigator_startup",
        "decision",
        "shutdown",
        "errors",
        "warnings",
    ]
    print_rows(rows, cols, fmt, title="audit logs")
    for f in report.files:
        for e in f.errors:
            out(f"error: {e}")
        for w in f.warnings:
            out(f"warning: {w}")
    rec = report.records
    total = ", ".join(f"{n} {k}" for k, n in sorted(rec.items()))
    n_err = sum(len(f.errors) for f in report.files)
    n_warn = sum(len(f.warnings) for f in report.files)
    verdict = "valid" if report.valid else "INVALID"
    out(
        f"{len(report.files)} files, {total or 'no records'}: {verdict} "
        f"({n_err} errors, {n_warn} warnings)"
    )
