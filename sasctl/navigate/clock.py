"""Time for the navigator: wall-clock on a real robot, simulated on the sim by default.

A simulated run of 1,000 instructions takes seconds, yet its timestamps advance by the
simulated navigation times, so the logs look like a session that took hours (M5 and the
stats read timestamps). `--realtime` uses the wall clock and really waits.
"""

from __future__ import annotations

import time
from typing import Protocol

# Real waits are sliced so that Ctrl-C is handled within a tenth of a second.
SLEEP_SLICE_S = 0.1


class Clock(Protocol):
    """Timestamps and waiting."""

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...


class WallClock:
    """Real time: `sleep` waits."""

    def now(self) -> float:
        """Seconds since the epoch."""
        return time.time()

    def sleep(self, seconds: float) -> None:
        """Wait, in slices so a signal handler runs promptly."""
        end = time.monotonic() + max(0.0, seconds)
        while (left := end - time.monotonic()) > 0:
            time.sleep(min(left, SLEEP_SLICE_S))


class SimClock:
    """Simulated time: starts at the wall clock, `sleep` advances it without waiting."""

    def __init__(self, start: float | None = None) -> None:
        self._wall0 = time.time()
        self._start = self._wall0 if start is None else start
        self._offset = 0.0

    def now(self) -> float:
        """Start time + real time elapsed + simulated waits."""
        return self._start + (time.time() - self._wall0) + self._offset

    def sleep(self, seconds: float) -> None:
        """Advance simulated time by `seconds` immediately."""
        self._offset += max(0.0, seconds)
