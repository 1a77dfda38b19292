"""The mission queue behind `sasctl run --listen`: HTTP clients submit, the navigator loop takes.

One robot runs one mission at a time: `MissionBook` is the FIFO queue the navigator iterates
over as its instruction source (the same `Navigator.run_all` loop a file or a pipe feeds), and
the record of every mission: queued, running, done (with its logged decision record) or
cancelled (still queued when the run stopped). It is shared by the navigator's thread and the
server's event loop, so every method takes the lock; subscribers (the SSE stream) are woken on
their own event loop with `call_soon_threadsafe`, and one that cannot keep up is dropped rather
than ever blocking the navigator.
"""

from __future__ import annotations

import asyncio
import threading
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from sasctl.audit.record import Decision, decision_record

QUEUED, RUNNING, DONE, CANCELLED = "queued", "running", "done", "cancelled"
# How often a waiting navigator looks at the stop flag (SIGTERM sets it without waking us).
STOP_POLL_S = 0.2
SUBSCRIBER_BACKLOG = 256  # decisions an SSE client may fall behind before it is dropped


class QueueFull(Exception):
    """The queue holds as many missions as it may (HTTP 503)."""


class Closed(Exception):
    """The run is stopping: no new missions (HTTP 503)."""


@dataclass
class Mission:
    """One submitted instruction and what became of it."""

    id: str
    instruction: str
    status: str = QUEUED
    record: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """The JSON a client gets for `GET /missions/{id}`."""
        return {
            "id": self.id,
            "instruction": self.instruction,
            "status": self.status,
            "decision": self.record,
        }


@dataclass
class _Subscriber:
    loop: asyncio.AbstractEventLoop
    queue: asyncio.Queue[dict[str, Any] | None]


@dataclass
class MissionBook:
    """Queue + ledger of missions; the navigator iterates it, the server submits to it."""

    max_queued: int = 16
    should_stop: Callable[[], bool] = lambda: False
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _ready: threading.Condition = field(init=False)
    _queue: deque[Mission] = field(default_factory=deque)
    _missions: dict[str, Mission] = field(default_factory=dict)
    _current: Mission | None = None
    _subscribers: list[_Subscriber] = field(default_factory=list)
    _closed: bool = False
    _count: int = 0

    def __post_init__(self) -> None:
        self._ready = threading.Condition(self._lock)

    # -- the server's side ------------------------------------------------------------------

    def submit(self, instruction: str) -> tuple[Mission, int]:
        """Queue an instruction; returns the mission and how many are ahead of it."""
        with self._lock:
            if self._closed:
                raise Closed()
            if len(self._queue) >= self.max_queued:
                raise QueueFull()
            self._count += 1
            m = Mission(f"m{self._count}", instruction)
            self._missions[m.id] = m
            ahead = len(self._queue) + (self._current is not None)
            self._queue.append(m)
            self._ready.notify()
            return m, ahead

    def get(self, mission_id: str) -> dict[str, Any] | None:
        """A mission's state (a copy), or None for an unknown id."""
        with self._lock:
            m = self._missions.get(mission_id)
            return None if m is None else m.as_dict()

    def status(self) -> dict[str, Any]:
        """Queue length, the running mission, subscriber count (for /health)."""
        with self._lock:
            return {
                "queued": len(self._queue),
                "running": None if self._current is None else self._current.id,
                "missions": self._count,
                "subscribers": len(self._subscribers),
                "accepting": not self._closed,
            }

    def subscribe(self) -> asyncio.Queue[dict[str, Any] | None]:
        """A queue of every decision logged from now on (None: the stream ends)."""
        q: asyncio.Queue[dict[str, Any] | None] = asyncio.Queue(SUBSCRIBER_BACKLOG)
        with self._lock:
            if self._closed:
                q.put_nowait(None)
            else:
                self._subscribers.append(_Subscriber(asyncio.get_running_loop(), q))
        return q

    def unsubscribe(self, q: asyncio.Queue[dict[str, Any] | None]) -> None:
        """Forget a subscriber (its client went away)."""
        with self._lock:
            self._subscribers = [s for s in self._subscribers if s.queue is not q]

    # -- the navigator's side ---------------------------------------------------------------

    def instructions(self) -> Iterator[str]:
        """The navigator's instruction source: missions in order, until closed or stopped."""
        while True:
            with self._lock:
                while not self._queue and not self._closed and not self.should_stop():
                    self._ready.wait(STOP_POLL_S)
                if self._closed or self.should_stop():
                    return
                m = self._queue.popleft()
                m.status = RUNNING
                self._current = m
            yield m.instruction

    def decided(self, decision: Decision) -> None:
        """The running mission's decision was logged: store it and tell the subscribers."""
        record = decision_record(decision)
        with self._lock:
            m, self._current = self._current, None
            if m is not None:
                m.status, m.record = DONE, record
            event = {"mission": None if m is None else m.id, "decision": record}
            self._publish(event)

    def close(self) -> None:
        """No more missions: cancel the queued ones, end every stream, stop the iterator."""
        with self._lock:
            self._closed = True
            for m in [*self._queue, *([self._current] if self._current else [])]:
                m.status = CANCELLED
            self._queue.clear()
            self._current = None
            self._publish(None)
            self._subscribers = []
            self._ready.notify_all()

    def _publish(self, event: dict[str, Any] | None) -> None:
        keep: list[_Subscriber] = []
        for s in self._subscribers:
            try:
                s.loop.call_soon_threadsafe(_offer, s.queue, event)
            except RuntimeError:  # its event loop is gone
                continue
            keep.append(s)
        self._subscribers = keep


def _offer(q: asyncio.Queue[dict[str, Any] | None], event: dict[str, Any] | None) -> None:
    """Runs on the subscriber's loop: a client too far behind gets the end of its stream."""
    try:
        q.put_nowait(event)
    except asyncio.QueueFull:
        while not q.empty():
            q.get_nowait()
        q.put_nowait(None)
