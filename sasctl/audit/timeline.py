"""A debug timeline of a run: `SASCTL_TIMELINE=1` prints when each phase starts and ends.

For finding the serial part of a big `extract` (worker start-up, the first unit delivered, the
end of reading, M1..M5, the M5 write): each `mark` writes one line to stderr with the seconds
since the origin, the process (parent or worker pid) and the event. The origin is the value of
SASCTL_TIMELINE when it is a Unix time (`bench extract --timeline` passes the moment it started
the process, so interpreter start-up and imports are counted), else this module's import.
Workers inherit the variable, and `time.time()` is one clock for every process, so their lines
interleave with the parent's on one axis. Unset (the default), `mark` costs one dict lookup.
"""

from __future__ import annotations

import os
import sys
import time

VAR = "SASCTL_TIMELINE"
_PARENT = os.getpid()


def _origin(value: str | None) -> float:
    try:
        return float(value) if value and float(value) > 1e9 else time.time()
    except ValueError:
        return time.time()


_ORIGIN = _origin(os.environ.get(VAR))


def enabled() -> bool:
    """Whether marks are printed (SASCTL_TIMELINE set and not 0)."""
    return os.environ.get(VAR, "0") not in ("", "0")


def mark(event: str) -> None:
    """Print `event` with the seconds since the origin, when the timeline is enabled."""
    if not enabled():
        return
    pid = os.getpid()
    who = "main" if pid == _PARENT else f"w{pid}"
    sys.stderr.write(f"timeline {time.time() - _ORIGIN:8.3f} s  {who:9} {event}\n")
    sys.stderr.flush()
