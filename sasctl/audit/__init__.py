"""Audit logs: JSON Schema validation, the reader (frames), the writer."""

from sasctl.audit.discover import discover
from sasctl.audit.lines import Issue, Record, read_lines
from sasctl.audit.reader import AuditLog, read_logs

__all__ = ["AuditLog", "Issue", "Record", "discover", "read_lines", "read_logs"]
