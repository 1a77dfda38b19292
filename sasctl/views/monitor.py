"""`sasctl monitor`: the per-platform table and the recent anomalies, as one rich renderable."""

from __future__ import annotations

import statistics
import sys
import threading
from pathlib import Path
from typing import Any

import orjson
from rich.console import Group
from rich.table import Table
from rich.text import Text

from sasctl.errors import UsageError
from sasctl.monitor.state import Event, MonitorState, PlatformTally, percentile

COLUMNS = (
    "platform", "sessions", "decisions", "fast path", "resolve ms p50/p95", "VLM ms p50/p95",
    "outcomes", "blocked", "failed esc.", "scenarios", "digest",
)  # fmt: skip


def _ms(values: list[float]) -> str:
    if not values:
        return "–"
    return f"{_num(statistics.median(values))} / {_num(percentile(values, 95))} (n={len(values)})"


def _num(v: float | None) -> str:
    if v is None:
        return "–"
    return f"{v:,.0f}" if v >= 100 else f"{v:.3g}"


def _counts(c: dict[str, int], limit: int = 6) -> str:
    items = sorted(c.items(), key=lambda kv: (-kv[1], kv[0]))
    text = ", ".join(f"{k} {v}" for k, v in items[:limit])
    return text + (", …" if len(items) > limit else "")


def _row(t: PlatformTally) -> list[Any]:
    rate = f"{t.fast_path}/{t.decisions} ({t.fast_path / t.decisions:.0%})" if t.decisions else "–"
    outcomes = Text(_counts(dict(t.outcomes)))
    return [
        t.platform_id + (" ●" if t.open_sessions > 0 else ""),
        str(len(t.sessions)),
        str(t.decisions),
        rate,
        _ms(t.resolve_ms),
        _ms(t.vlm_ms),
        outcomes,
        Text(str(t.blocked), style="bold red" if t.blocked else ""),
        Text(str(t.failed_escalations), style="bold red" if t.failed_escalations else ""),
        _counts(dict(t.scenarios)),
        t.digest or "–",
    ]


def _anomaly(e: Event) -> Text:
    where = e.file if e.line is None else f"{e.file}:{e.line}"
    who = e.data.get("platform_id") or ""
    what = "; ".join(e.anomalies)
    ins = e.data.get("instruction")
    line = Text(f"{where} ", style="dim")
    line.append(f"{who} " if who else "", style="cyan")
    line.append(what, style="yellow" if e.event == "issue" else "bold red")
    if ins:
        line.append(f"  {ins!r}", style="dim")
    return line


def _latest(events: list[Event]) -> Table:
    t = Table(title="latest decisions", title_justify="left")
    for c in ("where", "platform", "scenario", "instruction", "method", "node", "outcome",
              "resolve ms", "VLM ms"):  # fmt: skip
        t.add_column(c, overflow="fold")
    for e in events:
        d = e.data
        style = "bold red" if e.anomalies else ""
        t.add_row(
            f"{e.file}:{e.line}",
            str(d.get("platform_id") or ""),
            str(d.get("scenario") or "–"),
            str(d.get("instruction") or ""),
            str(d.get("resolution_method") or ""),
            "" if d.get("node_id") is None else str(d["node_id"]),
            Text(str(d.get("nav_outcome") or ""), style=style),
            _num(d.get("resolve_ms")),
            _num(d.get("vlm_ms") or None),
        )
    return t


def monitor_view(
    state: MonitorState, title: str, unfinished: list[tuple[str, int]] | None = None
) -> Group:
    """The live view: a row per platform (● = a session still open), the latest decisions
    with their scenario, recent anomalies and last lines still waiting for their end."""
    table = Table(title=title, title_justify="left")
    for c in COLUMNS:
        table.add_column(c, overflow="fold")
    for pid in sorted(state.platforms):
        table.add_row(*_row(state.platforms[pid]))
    parts: list[Any] = [table]
    if state.latest:
        parts.append(_latest(list(state.latest)))
    if state.recent:
        parts.append(Text("recent anomalies:", style="bold"))
        parts.extend(_anomaly(e) for e in state.recent)
    elif state.platforms:
        parts.append(Text("no anomalies", style="green"))
    else:
        parts.append(Text("no decisions yet", style="dim"))
    for name, size in unfinished or ():
        parts.append(Text(f"{name}: last line unfinished ({size} bytes so far)", style="yellow"))
    return Group(*parts)


def show_monitor(
    root: Path,
    *,
    once: bool,
    as_json: bool,
    csv_path: Path | None,
    interval: float,
    vlm_timeout_s: float,
    scenarios: Path | None,
) -> None:
    """Run the monitor: a live view (or JSON Lines) until Ctrl-C, or one snapshot (`once`)."""
    from rich.live import Live

    from sasctl.monitor.run import CsvSink, Monitor, Sink, json_sink, new_state
    from sasctl.monitor.watch import open_waiter
    from sasctl.render import console
    from sasctl.stats.scenarios import load_scenarios

    if interval <= 0:
        raise UsageError(f"--interval {interval:g}: must be a positive number of seconds")
    state = new_state(load_scenarios(scenarios), vlm_timeout_s)
    sinks: list[Sink] = []
    csv_sink = CsvSink(csv_path) if csv_path is not None else None
    if csv_sink is not None:
        sinks.append(csv_sink)
    if as_json:
        sinks.append(json_sink(sys.stdout))
    mon = Monitor(root, state, sinks)
    try:
        if once:
            mon.once()
            if as_json:
                _summary(state)
            else:
                console().print(monitor_view(state, f"sasctl monitor {root}"))
            return
        stop = threading.Event()
        waiter = open_waiter(root, interval)
        title = f"sasctl monitor {root} (following, {waiter.kind}; Ctrl-C to stop)"
        try:
            if as_json:
                mon.follow(stop, interval=interval, waiter=waiter)
            else:
                with Live(
                    monitor_view(state, title), console=console(), auto_refresh=False
                ) as live:

                    def redraw(_: list[Event]) -> None:
                        view = monitor_view(state, title, mon.follower.unfinished())
                        live.update(view, refresh=True)

                    mon.sinks.append(redraw)
                    mon.follow(stop, interval=interval, waiter=waiter)
        except KeyboardInterrupt:
            pass
        if as_json:
            _summary(state)
    finally:
        if csv_sink is not None:
            csv_sink.close()


def _summary(state: MonitorState) -> None:
    sys.stdout.write(orjson.dumps(state.summary(), option=orjson.OPT_SORT_KEYS).decode() + "\n")
