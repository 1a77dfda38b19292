"""What the monitor knows: one event per record as it arrives, and the per-platform tallies.

A decision is flattened with the decision frame's own columns (`sasctl.audit.columns`), so the
monitor's `resolve_ms`, `vlm_ms` or `allowed` mean exactly what the frame's do; its scenario is
the stats classifier's (`sasctl.stats.scenarios`), its fast-path flag the stats rule.
Anomalies: a blocked action, a failed escalation (`vlm_failed`), a missed or aborted
navigation, a VLM call longer than the timeout, and any line the reader cannot take.
"""

from __future__ import annotations

import math
import statistics
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any

from sasctl.audit.columns import DECISION, coercer, getter
from sasctl.audit.lines import KNOWN_TYPES, Issue, Record
from sasctl.monitor.follow import Item, Rotated
from sasctl.stats.scenarios import ScenarioSet, is_fast_path

# The decision columns an event carries, in this order (also the CSV's columns after `file`).
EVENT_COLUMNS = (
    "session_id", "platform_id", "seq", "timestamp", "instruction", "scenario",
    "resolution_method", "node_id", "node_name", "nav_outcome", "allowed", "validation_reason",
    "fast_path", "resolve_ms", "vlm_ms", "vlm_queue_ms", "nav_total_s", "vlm_parse_status",
    "digest", "anomalies",
)  # fmt: skip
_FLAT = tuple(
    (name, getter(path), coercer(dtype))
    for name, dtype, path in DECISION
    if name in EVENT_COLUMNS or name == "escalation_reason"
)
MISSES = frozenset({"missed", "fallback_missed", "aborted"})
RECENT = 12  # anomalies kept for the live view
LATEST = 8  # decisions kept for the live view


def percentile(values: list[float], q: float) -> float | None:
    """Nearest-rank percentile (q in (0, 100]) of a non-empty list; None when empty."""
    if not values:
        return None
    ordered = sorted(values)
    return ordered[max(1, math.ceil(q / 100.0 * len(ordered))) - 1]


@dataclass(frozen=True, slots=True)
class Event:
    """One thing that happened: a record arrived, a line was unreadable, a file rotated."""

    event: str  # session_start | navigator_startup | decision | shutdown | issue | rotated
    file: str
    line: int | None
    data: dict[str, Any]

    @property
    def anomalies(self) -> list[str]:
        """What is wrong with it (empty for a normal record)."""
        return list(self.data.get("anomalies") or ())

    def as_dict(self) -> dict[str, Any]:
        """The JSON Lines form (`--format json`)."""
        return {"event": self.event, "file": self.file, "line": self.line, **self.data}


@dataclass
class PlatformTally:
    """Running figures for one platform."""

    platform_id: str
    sessions: set[str] = field(default_factory=set)
    decisions: int = 0
    fast_path: int = 0
    resolve_ms: list[float] = field(default_factory=list)
    vlm_ms: list[float] = field(default_factory=list)
    outcomes: Counter[str] = field(default_factory=Counter)
    scenarios: Counter[str] = field(default_factory=Counter)
    blocked: int = 0
    failed_escalations: int = 0
    anomalies: int = 0
    digest: str | None = None
    open_sessions: int = 0

    def as_dict(self) -> dict[str, Any]:
        """JSON form (the `--once --format json` summary)."""
        return {
            "platform_id": self.platform_id,
            "sessions": len(self.sessions),
            "running": self.open_sessions,
            "decisions": self.decisions,
            "fast_path": self.fast_path,
            "fast_path_rate": self.fast_path / self.decisions if self.decisions else None,
            "resolve_ms_median": _median(self.resolve_ms),
            "resolve_ms_p95": percentile(self.resolve_ms, 95),
            "vlm_calls": len(self.vlm_ms),
            "vlm_ms_median": _median(self.vlm_ms),
            "vlm_ms_p95": percentile(self.vlm_ms, 95),
            "outcomes": dict(sorted(self.outcomes.items())),
            "blocked": self.blocked,
            "failed_escalations": self.failed_escalations,
            "scenarios": dict(sorted(self.scenarios.items())),
            "anomalies": self.anomalies,
            "digest": self.digest,
        }


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


@dataclass
class _FileContext:
    platform_id: str | None = None
    session_id: str | None = None
    digest: str | None = None
    closed: bool = False


@dataclass
class MonitorState:
    """Turns followed items into events and keeps the tallies the view shows."""

    scenarios: ScenarioSet
    vlm_timeout_s: float
    platforms: dict[str, PlatformTally] = field(default_factory=dict)
    recent: deque[Event] = field(default_factory=lambda: deque(maxlen=RECENT))
    latest: deque[Event] = field(default_factory=lambda: deque(maxlen=LATEST))
    issues: int = 0
    _files: dict[str, _FileContext] = field(default_factory=dict)

    def take(self, items: list[Item]) -> list[Event]:
        """The events for newly followed items (tallies updated)."""
        out = [self._event(it) for it in items]
        events = [e for e in out if e is not None]
        for e in events:
            if e.anomalies:
                self.recent.append(e)
            if e.event == "decision":
                self.latest.append(e)
        return events

    def summary(self) -> dict[str, Any]:
        """Every platform's figures (the `--format json` closing object)."""
        return {
            "event": "summary",
            "issues": self.issues,
            "platforms": [self.platforms[p].as_dict() for p in sorted(self.platforms)],
        }

    def _tally(self, platform_id: str) -> PlatformTally:
        if platform_id not in self.platforms:
            self.platforms[platform_id] = PlatformTally(platform_id)
        return self.platforms[platform_id]

    def _event(self, item: Item) -> Event | None:
        if isinstance(item, Rotated):
            ctx = self._files.pop(item.file, None)
            if ctx is not None and ctx.platform_id and not ctx.closed:
                self._tally(ctx.platform_id).open_sessions -= 1
            return Event("rotated", item.file, None, {"how": item.how})
        if isinstance(item, Issue):
            self.issues += 1
            data: dict[str, Any] = {
                "kind": item.kind, "message": item.message, "anomalies": [item.message]
            }  # fmt: skip
            return Event("issue", item.file, item.line, data)
        return self._record(item)

    def _record(self, rec: Record) -> Event | None:
        kind = rec.data.get("_type")
        if not isinstance(kind, str) or kind not in KNOWN_TYPES:
            self.issues += 1
            msg = f"unknown record type {kind!r} skipped"
            data: dict[str, Any] = {"kind": "unknown_type", "message": msg, "anomalies": [msg]}
            return Event("issue", rec.file, rec.line, data)
        ctx = self._files.setdefault(rec.file, _FileContext())
        d = rec.data
        platform = d.get("platform_id") if isinstance(d.get("platform_id"), str) else None
        if kind == "session_start":
            sid = d.get("session_id")
            ctx.session_id = sid if isinstance(sid, str) else ctx.session_id
            return Event(kind, rec.file, rec.line, {"session_id": ctx.session_id,
                                                    "platform_id": platform})  # fmt: skip
        if kind == "navigator_startup":
            if platform and ctx.platform_id is None:
                self._tally(platform).open_sessions += 1
            ctx.platform_id = platform or ctx.platform_id
            ctx.digest = _digest(d)
            if ctx.platform_id:
                t = self._tally(ctx.platform_id)
                t.digest = ctx.digest
                t.sessions.add(ctx.session_id or rec.file)
            data = {"session_id": ctx.session_id, "platform_id": ctx.platform_id,
                    "version": d.get("version"), "digest": ctx.digest}  # fmt: skip
            return Event(kind, rec.file, rec.line, data)
        if kind == "shutdown":
            if ctx.platform_id and not ctx.closed:
                self._tally(ctx.platform_id).open_sessions -= 1
            ctx.closed = True
            data = {"session_id": ctx.session_id, "platform_id": ctx.platform_id,
                    "reason": d.get("reason"), "decisions": d.get("decisions")}  # fmt: skip
            return Event(kind, rec.file, rec.line, data)
        return Event(kind, rec.file, rec.line, self._decision(d, ctx, platform))

    def _decision(
        self, d: dict[str, Any], ctx: _FileContext, platform: str | None
    ) -> dict[str, Any]:
        row = {name: coerce(get(d)) for name, get, coerce in _FLAT}
        pid = platform or ctx.platform_id or "unknown"
        row.update(
            session_id=ctx.session_id,
            platform_id=pid,
            scenario=self.scenarios.classify(row["instruction"]),
            fast_path=is_fast_path(row["resolution_method"], row["allowed"]),
            digest=ctx.digest,
        )
        outcome = row["nav_outcome"]
        blocked = outcome == "blocked" or row["allowed"] is False
        failed = outcome == "vlm_failed"
        anomalies: list[str] = []
        if blocked:
            anomalies.append(f"blocked: {row['validation_reason'] or outcome}")
        if failed:
            anomalies.append(f"vlm_failed: {row['vlm_parse_status'] or 'no usable node'}")
        if outcome in MISSES:
            anomalies.append(f"navigation {outcome}")
        vlm = row["vlm_ms"]
        if vlm is not None and vlm > self.vlm_timeout_s * 1000.0:
            anomalies.append(f"VLM call {vlm / 1000.0:.1f} s > timeout {self.vlm_timeout_s:g} s")
        row["anomalies"] = anomalies
        t = self._tally(pid)
        t.decisions += 1
        t.fast_path += row["fast_path"]
        if row["resolve_ms"] is not None:
            t.resolve_ms.append(row["resolve_ms"])
        if vlm:  # 0.0 means no VLM call was made
            t.vlm_ms.append(vlm)
        t.outcomes[outcome or "none"] += 1
        if row["scenario"]:
            t.scenarios[row["scenario"]] += 1
        t.blocked += blocked
        t.failed_escalations += failed
        t.anomalies += bool(anomalies)
        return {k: row.get(k) for k in EVENT_COLUMNS}


def _digest(startup: dict[str, Any]) -> str | None:
    md5 = startup.get("memory_digest_hash")
    status = startup.get("memory_status")
    if isinstance(md5, str) and md5:
        return md5[:8] if not isinstance(status, str) else f"{md5[:8]} ({status})"
    return status if isinstance(status, str) else None
