"""Audit logs: JSON Schema validation, the reader (frames), the writer.

The names below load on first use (PEP 562): `sasctl resolve` and `sasctl run` import
`sasctl.audit.*` modules without paying for polars, which only the reader needs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sasctl.lazy import lazy_exports

if TYPE_CHECKING:
    from sasctl.audit.discover import discover
    from sasctl.audit.lines import Issue, Record, read_lines
    from sasctl.audit.reader import AuditLog, AuditScan, read_logs, scan_logs

_HOME = {
    "discover": "discover",
    "Issue": "lines",
    "Record": "lines",
    "read_lines": "lines",
    "AuditLog": "reader",
    "read_logs": "reader",
    "AuditScan": "reader",
    "scan_logs": "reader",
}
__all__ = [
    "AuditLog",
    "AuditScan",
    "Issue",
    "Record",
    "discover",
    "read_lines",
    "read_logs",
    "scan_logs",
]

__getattr__ = lazy_exports(__name__, _HOME)
