"""`sasctl monitor`: following growing logs (torn lines, rotation, crashes), the view, the sinks."""

from __future__ import annotations

import csv
import os
import shutil
import threading
import time
from pathlib import Path

import orjson
import pytest
from typer.testing import CliRunner

from sasctl.audit.lines import Issue, Record
from sasctl.cli import app
from sasctl.errors import UsageError
from sasctl.monitor.follow import Follower, Rotated
from sasctl.monitor.run import Monitor, json_sink, new_state, request_stop
from sasctl.monitor.state import Event, percentile
from sasctl.monitor.watch import open_waiter
from sasctl.stats.scenarios import load_scenarios
from tests.conftest import DATASET
from tests.run_helpers import wait_until

LOG_A = DATASET / "session_a" / "audits" / "audit_20260423_111403.jsonl"
LINES = LOG_A.read_bytes().splitlines(keepends=True)
runner = CliRunner()


def kinds(items: list[object]) -> list[str]:
    out = []
    for it in items:
        if isinstance(it, Record):
            out.append(str(it.data["_type"]))
        elif isinstance(it, Issue):
            out.append(f"issue:{it.kind}")
        else:
            assert isinstance(it, Rotated)
            out.append(f"{it.how}")
    return out


def test_a_torn_line_waits_for_its_end(tmp_path: Path) -> None:
    log = tmp_path / "a.jsonl"
    first, second = LINES[0], LINES[1]
    log.write_bytes(first + second[:40])
    f = Follower(tmp_path)
    assert kinds(f.poll()) == ["session_start"]
    assert f.poll() == []  # nothing new; the half line is held back
    assert f.unfinished() == [("a.jsonl", 40)]
    with log.open("ab") as fh:
        fh.write(second[40:])
    (rec,) = f.poll()
    assert isinstance(rec, Record) and rec.line == 2 and rec.data["_type"] == "navigator_startup"
    assert f.unfinished() == []
    f.close()


def test_new_files_rotation_truncation_and_memory_files(tmp_path: Path) -> None:
    (tmp_path / "memory").mkdir()
    (tmp_path / "memory" / "m3.jsonl").write_bytes(b'{"instruction": "x"}\n')
    log = tmp_path / "a.jsonl"
    log.write_bytes(b"".join(LINES[:3]))
    f = Follower(tmp_path)
    assert kinds(f.poll()) == ["session_start", "navigator_startup", "decision"]
    # rotation: the writer appends one more line, the log is renamed away, a new one starts
    with log.open("ab") as fh:
        fh.write(LINES[3])
    log.rename(tmp_path / "a.jsonl.1")
    log.write_bytes(LINES[0])
    got = f.poll()
    assert kinds(got) == ["decision", "rotated", "session_start"]
    assert isinstance(got[-1], Record) and got[-1].line == 1
    # truncated in place (copytruncate): read again from the start
    log.write_bytes(LINES[0][:10])
    assert kinds(f.poll()) == ["truncated"]
    assert kinds(f.finish()) == ["issue:truncated_line"]  # a crash mid-line, reported at the end
    (tmp_path / "b.jsonl").write_bytes(LINES[0] + b"not json\n")
    assert kinds(f.poll()) == ["session_start", "issue:invalid_json"]
    os.remove(tmp_path / "b.jsonl")
    assert kinds(f.poll()) == ["removed"]
    assert f.count == 1
    f.close()


def _writer(path: Path, chunks: list[bytes], rotate_at: int | None, pause: float) -> None:
    """Append chunks (torn lines included), rotating the file once, then crash mid-line."""
    for i, chunk in enumerate(chunks):
        if i == rotate_at:
            path.rename(path.with_suffix(".jsonl.1"))
        with path.open("ab") as fh:
            fh.write(chunk)
        time.sleep(pause)


@pytest.mark.parametrize("inotify", [True, False], ids=["inotify", "poll"])
def test_following_a_writer_with_rotation_and_a_crash(tmp_path: Path, inotify: bool) -> None:
    logs = tmp_path / "logs"
    logs.mkdir()
    state = new_state(load_scenarios(), 120.0)
    seen: list[Event] = []
    lock = threading.Lock()

    def collect(events: list[Event]) -> None:
        with lock:
            seen.extend(events)

    mon = Monitor(logs, state, [collect])
    # With inotify and an hour-long poll interval only file events can wake the monitor.
    interval = 3600.0 if inotify else 0.05
    waiter = open_waiter(logs, interval, use_inotify=inotify)
    assert waiter.kind == ("inotify" if inotify else "poll")
    stop = threading.Event()
    t = threading.Thread(target=mon.follow, args=(stop,), kwargs={"interval": interval,
                                                                  "waiter": waiter})  # fmt: skip
    t.start()
    try:
        body = LINES[:12]
        # every line written in two pieces: the monitor must never see half a record
        chunks = [p for line in body for p in (line[:25], line[25:])]
        chunks += [LINES[12][:30]]  # the crash: a record cut short, never completed
        w = threading.Thread(target=_writer, args=(logs / "s.jsonl", chunks, 12, 0.005))
        w.start()
        w.join()
        (logs / "sub").mkdir()  # a new directory and a file in it are followed too
        (logs / "sub" / "t.jsonl").write_bytes(b"".join(LINES[:3]))

        def count(kind: str) -> int:
            with lock:
                return sum(1 for e in seen if e.event == kind)

        wait_until(lambda: count("decision") == 11, "11 decisions")
    finally:
        request_stop(stop, waiter)
        t.join(10)
    assert not t.is_alive()
    with lock:
        events = list(seen)
    assert [e.event for e in events if e.event == "rotated"] == ["rotated"]
    assert not [e for e in events if e.event == "issue"]  # torn pieces were never decoded alone
    decisions = [e for e in events if e.event == "decision"]
    assert [e.data["seq"] for e in decisions if e.file == "s.jsonl"] == list(range(1, 11))
    assert {e.file for e in decisions} == {"s.jsonl", "sub/t.jsonl"}
    assert state.platforms["xplorer-c"].decisions == 11
    assert mon.follower.finish() == []  # closed; the crash tail is reported by --once below
    out = runner.invoke(app, ["monitor", str(logs), "--once", "--format", "json"])
    assert out.exit_code == 0, out.output
    tail = [orjson.loads(x) for x in out.output.splitlines()]
    assert [e["kind"] for e in tail if e["event"] == "issue"] == ["truncated_line"]


def _paper_sessions(tmp_path: Path) -> Path:
    """Sessions A-C only (the paper's 165 decisions; session E has its own tests)."""
    data = tmp_path / "data"
    for s in ("session_a", "session_b", "session_c"):
        shutil.copytree(DATASET / s, data / s)
    return data


def test_once_table_json_and_csv_on_the_dataset(tmp_path: Path) -> None:
    csv_path = tmp_path / "decisions.csv"
    paper = _paper_sessions(tmp_path)
    res = runner.invoke(app, ["monitor", str(paper), "--once", "--csv", str(csv_path)])
    assert res.exit_code == 0, res.output
    assert "xplorer-b" in res.output and "xplorer-c" in res.output
    assert "97241265" in res.output
    assert "latest decisions" in res.output and "pair2_C" in res.output  # session_c comes last
    rows = list(csv.DictReader(csv_path.open()))
    assert len(rows) == 165
    assert {r["platform_id"] for r in rows} == {"xplorer-b", "xplorer-c"}
    assert sum(r["fast_path"] == "true" for r in rows) == 155
    assert sum(r["scenario"] == "S3new" for r in rows) == 10
    again = runner.invoke(app, ["monitor", str(paper), "--once", "--csv", str(csv_path)])
    assert again.exit_code == 0, again.output
    assert list(csv.DictReader(csv_path.open())) == rows  # a rerun appends no decision twice
    one = runner.invoke(app, ["monitor", str(paper), "--once", "--format", "json"])
    two = runner.invoke(app, ["monitor", str(paper), "--once", "--format", "json"])
    assert one.exit_code == 0 and one.output == two.output  # deterministic
    events = [orjson.loads(x) for x in one.output.splitlines()]
    assert sum(e["event"] == "decision" for e in events) == 165
    summary = events[-1]
    assert summary["event"] == "summary"
    c = next(p for p in summary["platforms"] if p["platform_id"] == "xplorer-c")
    assert c["decisions"] == 87 and c["vlm_calls"] == 10
    assert c["outcomes"] == {"fallback_missed": 14, "missed": 3, "mission_complete": 70}


def test_anomalies_are_flagged(tmp_path: Path) -> None:
    start, startup, decision = (orjson.loads(x) for x in LINES[:3])

    def with_(**kw: object) -> bytes:
        return orjson.dumps({**decision, **kw}) + b"\n"

    blocked = {"allowed": False, "reason": "BLOCK: node_exists: 99 is not in the route graph",
               "checks_passed": [], "checks_failed": ["node_exists"]}  # fmt: skip
    body = [
        orjson.dumps(start) + b"\n",
        orjson.dumps(startup) + b"\n",
        with_(nav_outcome="blocked", validation=blocked),
        with_(nav_outcome="vlm_failed", resolution_method="escalated", node_id=None),
        with_(timing={**decision["timing"], "vlm_ms": 130_000.0}),
        with_(nav_outcome="missed"),
        b'{"_type": "nonsense"}\n',
    ]
    (tmp_path / "x.jsonl").write_bytes(b"".join(body))
    state = new_state(load_scenarios(), 120.0)
    Monitor(tmp_path, state).once()
    anomalies = [a for e in state.recent for a in e.anomalies]
    assert anomalies == [
        "blocked: BLOCK: node_exists: 99 is not in the route graph",
        "vlm_failed: no usable node",
        "VLM call 130.0 s > timeout 120 s",
        "navigation missed",
        "unknown record type 'nonsense' skipped",
    ]
    t = state.platforms["xplorer-c"]
    assert (t.blocked, t.failed_escalations, t.decisions) == (1, 1, 4)
    res = runner.invoke(app, ["monitor", str(tmp_path), "--once"])
    assert "recent anomalies" in res.output and "vlm_failed" in res.output
    from rich.console import Console

    from sasctl.views.monitor import monitor_view

    con = Console(record=True, width=240)
    con.print(monitor_view(state, "t", [("x.jsonl", 12)]))
    assert "x.jsonl: last line unfinished (12 bytes so far)" in con.export_text()


def test_json_sink_and_bad_options(tmp_path: Path) -> None:
    import io

    buf = io.StringIO()
    json_sink(buf)([Event("rotated", "a.jsonl", None, {"how": "rotated"})])
    assert orjson.loads(buf.getvalue()) == {
        "event": "rotated", "file": "a.jsonl", "line": None, "how": "rotated"
    }  # fmt: skip
    res = runner.invoke(app, ["monitor", str(tmp_path / "nope"), "--once"])
    assert isinstance(res.exception, UsageError)
    assert str(res.exception).endswith("nope: no such file or directory")
    res = runner.invoke(app, ["monitor", str(tmp_path), "--once", "--format", "csv"])
    assert isinstance(res.exception, UsageError) and "(use --csv FILE)" in str(res.exception)
    assert percentile([5.0, 1.0, 3.0, 2.0, 4.0], 95) == 5.0
    assert percentile([1.0] * 19 + [9.0], 95) == 1.0 and percentile([], 50) is None


def test_the_command_follows_until_ctrl_c(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys

    from tests.conftest import ROOT

    proc = subprocess.Popen(
        [sys.executable, "-m", "sasctl", "monitor", str(tmp_path), "--format", "json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )
    assert proc.stdout is not None
    try:
        (tmp_path / "live.jsonl").write_bytes(b"".join(LINES[:4]))
        got = [orjson.loads(proc.stdout.readline()) for _ in range(4)]
        assert [e["event"] for e in got] == [
            "session_start", "navigator_startup", "decision", "decision"
        ]  # fmt: skip
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    summary = orjson.loads(rest.splitlines()[-1])
    assert summary["event"] == "summary" and summary["platforms"][0]["decisions"] == 2


def test_csv_that_is_not_a_monitor_csv_is_refused_and_kept(tmp_path: Path) -> None:
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    res = runner.invoke(app, ["monitor", str(DATASET / "session_a"), "--once", "--csv", str(other)])
    assert isinstance(res.exception, UsageError)  # exit 2 once cli.main maps it
    assert "other.csv: line 1: not a monitor CSV" in str(res.exception)
    assert other.read_text() == "a,b\n1,2\n"
