"""`sasctl monitor LOGDIR`: follow the logs, keep the state, hand every batch of events on.

`once()` reads what is there (a last line still without its newline is reported as truncated,
as `sasctl validate` does) and returns; `follow()` keeps going until `stop` is set, waking on
inotify events or a bounded poll. Sinks receive each batch of events in arrival order: the
CSV sink appends one row per decision (the authors' per-session CSV), the JSON sink prints one
object per event; the live view redraws from the state.
"""

from __future__ import annotations

import csv
import io
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import orjson

from sasctl.errors import UsageError, opt
from sasctl.monitor.follow import Follower
from sasctl.monitor.state import EVENT_COLUMNS, Event, MonitorState
from sasctl.monitor.watch import Waiter, open_waiter
from sasctl.stats.scenarios import ScenarioSet

Sink = Callable[[list[Event]], None]
CSV_COLUMNS = ("file", "line", *EVENT_COLUMNS)


@dataclass
class Monitor:
    """A follower, its state and the sinks events go to."""

    root: Path
    state: MonitorState
    sinks: list[Sink] = field(default_factory=list)
    follower: Follower = field(init=False)

    def __post_init__(self) -> None:
        if not self.root.exists():
            raise UsageError(f"{self.root}: no such file or directory")
        self.follower = Follower(self.root)

    def step(self, final: bool = False) -> list[Event]:
        """Read what arrived, update the state, feed the sinks; `final` flushes torn tails."""
        items = self.follower.poll()
        if final:
            items += self.follower.finish()
        events = self.state.take(items)
        if events:
            for sink in self.sinks:
                sink(events)
        return events

    def once(self) -> MonitorState:
        """The current state of the logs (then the monitor is closed)."""
        try:
            self.step(final=True)
        finally:
            self.follower.close()
        return self.state

    def follow(
        self,
        stop: threading.Event,
        *,
        interval: float = 1.0,
        waiter: Waiter | None = None,
    ) -> MonitorState:
        """Follow until `stop` is set; wake on file events (inotify) or every `interval` s.

        Pass the `waiter` (from `open_waiter`) to be able to `request_stop` a blocked wait.
        """
        w = waiter or open_waiter(self.root, interval)
        try:
            while not stop.is_set():
                self.step()
                # inotify wakes on events (and its own safety interval); a poll every interval.
                w.wait(interval if w.kind == "poll" else 3600.0)
            self.step()
        finally:
            w.close()
            self.follower.close()
        return self.state


def request_stop(stop: threading.Event, waiter: Waiter | None) -> None:
    """Ask a following monitor to finish now (from a signal handler or another thread)."""
    stop.set()
    if waiter is not None:
        waiter.wake()


class CsvSink:
    """Appends one row per decision to a CSV file, header first when the file is new.

    A monitor restarted on the same directory reads every log from its start again, so the
    rows already in the file (keyed by `file`, `line`) are not written twice: appending is
    idempotent per decision, as `sasctl export` is per log file.
    """

    def __init__(self, path: Path) -> None:
        try:
            written = _written_rows(path)
            self.fh: IO[str] = path.open("a", encoding="utf-8", newline="")
        except OSError as exc:
            raise UsageError(f"{opt('csv_file')} {path}: cannot append ({exc.strerror})") from None
        self.writer = csv.writer(self.fh)
        self.written: set[tuple[str, str]] = set() if written is None else written
        if written is None:
            self.writer.writerow(CSV_COLUMNS)
            self.fh.flush()

    def __call__(self, events: list[Event]) -> None:
        """Write the decisions of a batch not in the file yet (flushed: a reader sees them)."""
        for e in events:
            key = (e.file, str(e.line))
            if e.event == "decision" and key not in self.written:
                self.written.add(key)
                self.writer.writerow([_cell(v) for v in _row(e)])
        self.fh.flush()

    def close(self) -> None:
        """Close the file."""
        self.fh.close()


def _written_rows(path: Path) -> set[tuple[str, str]] | None:
    """The (file, line) keys of an existing monitor CSV; None when the file is new or empty."""
    if not path.exists() or path.stat().st_size == 0:
        return None
    with path.open(encoding="utf-8", newline="") as fh:
        rows = csv.reader(fh)
        header = next(rows, None)
        if header is None or tuple(header) != CSV_COLUMNS:
            raise UsageError(
                f"{opt('csv_file')} {path}: line 1: not a monitor CSV (its header differs); "
                "give a new file"
            )
        return {(r[0], r[1]) for r in rows if len(r) >= 2}


def _row(e: Event) -> list[object]:
    return [e.file, e.line, *(e.data.get(c) for c in EVENT_COLUMNS)]


def _cell(v: object) -> object:
    if isinstance(v, list):
        return "; ".join(str(x) for x in v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return "" if v is None else v


def json_sink(out: IO[str]) -> Sink:
    """One JSON object per event per line (JSON Lines), flushed per batch."""

    def sink(events: list[Event]) -> None:
        buf = io.StringIO()
        for e in events:
            buf.write(orjson.dumps(e.as_dict(), option=orjson.OPT_SORT_KEYS).decode())
            buf.write("\n")
        out.write(buf.getvalue())
        out.flush()

    return sink


def new_state(scenarios: ScenarioSet, vlm_timeout_s: float) -> MonitorState:
    """An empty state (the timeout flags VLM calls that took longer)."""
    if vlm_timeout_s <= 0:
        raise UsageError(
            f"{opt('vlm_timeout')} {vlm_timeout_s:g}: must be a positive number of seconds"
        )
    return MonitorState(scenarios, vlm_timeout_s)
