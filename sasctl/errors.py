"""Error classes: each carries a one-line message naming file, line, field and the fix."""

from __future__ import annotations

EXIT_INVALID = 1
EXIT_USAGE = 2


class SasctlError(Exception):
    """Base class; the CLI prints `str(err)` on one line and exits with `exit_code`."""

    exit_code = EXIT_USAGE

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:
        return self.message


def located(path: object, message: str, line: int | None = None, field: str | None = None) -> str:
    """Format `file:line: field: message`, omitting the parts that are unknown."""
    where = str(path)
    if line is not None:
        where += f":{line}"
    if field:
        where += f": {field}"
    return f"{where}: {message}"


class UsageError(SasctlError):
    """Bad command-line usage: a path that does not exist, conflicting options."""


class EnvError(SasctlError):
    """A route graph, POI file or policy that cannot be used."""


class DatasetError(SasctlError):
    """An export dataset that cannot be written or read."""

    exit_code = EXIT_INVALID


class DigestError(SasctlError):
    """A digest or memory directory that cannot be compiled or written."""
