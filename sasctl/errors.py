"""Error classes: each carries a one-line message naming file, line, field and the fix."""

from __future__ import annotations

import math
import re
from collections.abc import Callable

# The exit codes of every command (README, "Exit codes").
EXIT_OK = 0
EXIT_INVALID = 1  # data found invalid, disagreements
EXIT_USAGE = 2  # usage or configuration error
EXIT_RUNTIME = 3  # a failure outside the program: robot or VLM unreachable, model not pulled
EXIT_INTERRUPTED = 130

# Library code names an option by its parameter name, wrapped by `opt()`; only the CLI knows
# how the option is spelled on the command line (and a renamed flag changes in cli.py alone).
_MARK = "\x1f"
_OPTION = re.compile(f"{_MARK}([a-z0-9_]+){_MARK}")


def opt(name: str) -> str:
    """An option named inside an error message, by its parameter name (`vlm_timeout`)."""
    return f"{_MARK}{name}{_MARK}"


def default_spelling(name: str) -> str:
    """`vlm_timeout` -> `--vlm-timeout`: how options are spelled unless the CLI says otherwise."""
    return "--" + name.replace("_", "-")


class SasctlError(Exception):
    """Base class; the CLI prints `str(err)` on one line and exits with `exit_code`."""

    exit_code = EXIT_USAGE

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:
        return self.render()

    def render(self, spell: Callable[[str], str] = default_spelling) -> str:
        """The message with every option named by `opt()` spelled by `spell`."""
        return _OPTION.sub(lambda m: spell(m[1]), self.message)


def first_line(exc: BaseException, limit: int = 200) -> str:
    """An exception's message cut to its first line (polars appends its whole query plan)."""
    text = str(exc).strip().split("\n", 1)[0].strip() or type(exc).__name__
    return text if len(text) <= limit else text[: limit - 1] + "…"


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


def check_seconds(flag: str, value: float) -> float:
    """`value` when it is a positive, finite number of seconds; else a UsageError naming `flag`.

    (`nan <= 0` is false, so a plain comparison lets NaN through to a timer that then fails.)
    """
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise UsageError(f"{flag} {value!r}: must be a positive, finite number of seconds")
    return float(value)


class ConfigError(SasctlError):
    """A config file or SASCTL_* variable that cannot be used (names file, key and fix)."""


class EmptySelection(UsageError):
    """A stats selection that keeps no decision of the logs given."""


class Unavailable(SasctlError):
    """Something outside the program failed: a robot or VLM that cannot be reached."""

    exit_code = EXIT_RUNTIME


class EnvError(SasctlError):
    """A route graph, POI file or policy that cannot be used."""


class ReaderError(SasctlError):
    """Audit logs none of which could be read (exit 1: the data, not the usage, is bad)."""

    exit_code = EXIT_INVALID


class DatasetError(SasctlError):
    """An export dataset that cannot be written or read."""

    exit_code = EXIT_INVALID


class DigestError(SasctlError):
    """A digest or memory directory that cannot be compiled or written."""
