"""Ctrl-C and SIGTERM for `sasctl run`: finish or abandon the current decision, then shut down.

The first Ctrl-C asks the loop to stop after the current decision; a second one abandons the
decision (the robot is stopped and the decision logged as `aborted`). SIGTERM stops like the
first Ctrl-C. The abandon exception is never raised while a record is being written: it is
deferred until the write is complete, so the log never holds a half-written line by our hand.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any


class Abandon(BaseException):
    """Raised by the second Ctrl-C: abandon the decision in progress."""


class Interrupts:
    """Signal state shared by the loop and the writer."""

    def __init__(self, notify: Callable[[str], None] | None = None) -> None:
        self.stop_reason: str | None = None
        self._notify = notify
        self._critical = 0
        self._idle = False
        self._pending = False
        self._saved: dict[int, Any] = {}

    @property
    def stop_requested(self) -> bool:
        """True once the user asked to stop."""
        return self.stop_reason is not None

    def request_stop(self, reason: str) -> None:
        """Stop after the current decision."""
        if self.stop_reason is None:
            self.stop_reason = reason

    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        if self._idle:
            # Waiting for the next instruction (a prompt, a pipe): nothing to finish, stop now.
            self.request_stop("interrupted")
            raise KeyboardInterrupt
        if self.stop_reason is None:
            self.stop_reason = "interrupted"
            if self._notify:
                self._notify("stopping after this decision (Ctrl-C again to abandon it)")
            return
        if self._critical:
            self._pending = True
            return
        raise Abandon()

    def _on_sigterm(self, signum: int, frame: FrameType | None) -> None:
        self.request_stop("terminated")

    @contextlib.contextmanager
    def installed(self) -> Iterator[Interrupts]:
        """Install the handlers (main thread only) for the duration of a run."""
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        self._saved = {
            signal.SIGINT: signal.signal(signal.SIGINT, self._on_sigint),
            signal.SIGTERM: signal.signal(signal.SIGTERM, self._on_sigterm),
        }
        try:
            yield self
        finally:
            for sig, handler in self._saved.items():
                signal.signal(sig, handler)

    @contextlib.contextmanager
    def idle(self) -> Iterator[None]:
        """Between decisions, waiting for input: Ctrl-C ends the run at once."""
        self._idle = True
        try:
            yield
        finally:
            self._idle = False

    @contextlib.contextmanager
    def critical(self) -> Iterator[None]:
        """A section an abandon must not cut (writing a record)."""
        self._critical += 1
        try:
            yield
        finally:
            self._critical -= 1
        if not self._critical and self._pending:
            self._pending = False
            raise Abandon()
