"""`sasctl run` as a user runs it: pipes, files, SIGKILL, Ctrl-C, two processes, bad input."""

from __future__ import annotations

import io
import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import orjson
import pytest

from sasctl.audit.validate import validate_paths
from sasctl.cli import main
from sasctl.navigate.backends import BackendOptions
from sasctl.navigate.session import RunOptions, run_session
from tests.conftest import ROOT, Ran, run_cli
from tests.run_helpers import DIGEST_B, decisions, records

MISSION = [
    "go to cb204",
    "Take me to the closest plant",
    "go to a place to take a short break for personal needs",
    "It is too hot in here, take me somewhere I can get some fresh air",
    "go to node 99",
    "don't take me to the restroom",
    "Take me somewhere pretty",
    "go to toilet m",
]


def _popen(*args: str, stdin: int | None = subprocess.PIPE) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "sasctl", "run", *args],
        stdin=stdin,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )


def _wait_for(pred: object, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():  # type: ignore[operator]
            return
        time.sleep(0.02)
    raise AssertionError("condition not reached in time")


def _lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


def _only_log(logs: Path) -> Path:
    found = sorted(logs.glob("audit_*.jsonl"))
    assert len(found) == 1, found
    return found[0]


def test_piped_mission_validates_and_reports(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    done = run_cli(
        "run", "--platform", "xplorer-c", "--logs", str(logs), "--seed", "7",
        "--digest", str(DIGEST_B), "--format", "json",
        stdin="\n".join(MISSION) + "\n",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = orjson.loads(done.stdout)
    log = _only_log(logs)
    assert summary["log"] == str(log)
    assert summary["decisions"] == 8 and summary["stop_reason"] == "end_of_input"
    assert summary["memory_status"] == "loaded"
    assert summary["nav_outcomes"]["blocked"] == 1
    assert summary["nav_outcomes"]["clarification_requested"] == 1
    assert summary["nav_outcomes"]["not_executed"] == 1
    # One status line per decision on stderr.
    lines = [x for x in done.stderr.splitlines() if x.startswith("[")]
    assert len(lines) == 8
    assert "[5] 'go to node 99' -> node 99 BLOCK: node_exists: 99" in lines[4]
    check = run_cli("validate", str(logs), "--format", "json")
    assert check.returncode == 0, check.stdout
    report = orjson.loads(check.stdout)
    assert report["records"] == {
        "decision": 8,
        "navigator_startup": 1,
        "session_start": 1,
        "shutdown": 1,
    }
    assert report["errors"] == [] and report["warnings"] == []


def test_a_digest_promotion_to_an_unknown_node_is_a_warning_not_a_crash(tmp_path: Path) -> None:
    doc = orjson.loads(DIGEST_B.read_bytes())
    doc["l3a_promotions_ready"][0]["node_id"] = -1
    bad = tmp_path / "d-1.json"
    bad.write_bytes(orjson.dumps(doc))
    logs = tmp_path / "logs"
    mission = "It is too hot in here, take me somewhere I can get some fresh air\ngo to cb204\n"
    done = run_cli("run", "--platform", "xplorer-b", "--logs", str(logs), "--digest", str(bad),
                   "-q", "--format", "json", stdin=mission)  # fmt: skip
    assert done.returncode == 0, done.stderr
    warning = f"{bad}: 1 promotion(s) ignored (preference_idx 0): node(s) -1 not in the route graph"
    assert done.stderr.splitlines() == [f"warning: {warning}"]
    startup = records(_only_log(logs))[1]
    assert (startup["memory_status"], startup["memory_warning"]) == ("loaded", warning)
    hot, cb204 = decisions(_only_log(logs))
    assert hot["resolution_method"] == "escalated" and hot["node_id"] is None
    assert cb204["node_id"] == 5 and cb204["nav_outcome"] == "mission_complete"


def test_same_seed_same_mission_same_robot_behaviour(tmp_path: Path) -> None:
    def trace(logs: Path) -> list[tuple[object, ...]]:
        done = run_cli(
            "run", "--platform", "xplorer-b", "--logs", str(logs), "--seed", "3", "-q",
            stdin="\n".join(MISSION * 3),
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        return [
            (d["node_id"], d["nav_outcome"], d["timing"]["nav_total_s"], d["extra"]["end_pose"])
            for d in decisions(_only_log(logs))
        ]

    assert trace(tmp_path / "a") == trace(tmp_path / "b")


def test_mission_file_with_comments(tmp_path: Path) -> None:
    mission = tmp_path / "mission.txt"
    mission.write_text("# session B return commands\n\ngo to cb204\n  go to toilet m  \n")
    logs = tmp_path / "logs"
    done = run_cli("run", "--platform", "xplorer-b", "--logs", str(logs), "--file", str(mission))
    assert done.returncode == 0, done.stderr
    assert [d["instruction"] for d in decisions(_only_log(logs))] == [
        "go to cb204",
        "go to toilet m",
    ]
    assert "sasctl run" in done.stdout  # the summary table


def test_bad_byte_in_the_mission_file_stops_with_a_shutdown_record(tmp_path: Path) -> None:
    mission = tmp_path / "mission.txt"
    mission.write_bytes(b"go to cb204\ngo to toilet m\ngo to \xff\xfe\ngo to cb204\n")
    logs = tmp_path / "logs"
    done = run_cli("run", "--platform", "xplorer-b", "--logs", str(logs), "--file", str(mission))
    assert done.returncode == 2
    assert done.stderr.splitlines()[-1] == (f"error: {mission}:3: not UTF-8 (byte 7 of the line)")
    recs = records(_only_log(logs))
    assert [r["_type"] for r in recs].count("decision") == 2
    assert recs[-1]["_type"] == "shutdown"
    assert recs[-1]["reason"].startswith("error: ") and f"{mission}:3" in recs[-1]["reason"]
    assert run_cli("validate", str(logs)).returncode == 0


def test_sigkill_mid_run_leaves_a_valid_prefix(tmp_path: Path) -> None:
    mission = tmp_path / "mission.txt"
    mission.write_text("\n".join(MISSION * 2500) + "\n")  # 20,000 instructions
    logs = tmp_path / "logs"
    proc = _popen("--platform", "xplorer-b", "--logs", str(logs), "--file", str(mission), "-q")
    _wait_for(lambda: len(list(logs.glob("*.jsonl"))) == 1 and _lines(_only_log(logs)) >= 300)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    log = _only_log(logs)
    recs = records(log)  # every complete line parses
    kinds = [r["_type"] for r in recs]
    assert kinds[:2] == ["session_start", "navigator_startup"]
    assert "shutdown" not in kinds
    seqs = [r["_seq"] for r in recs[1:]]
    assert seqs == list(range(len(seqs)))  # no gap, no duplicate
    assert len(recs) < 20_002
    check = run_cli("validate", str(log), "--format", "json")
    assert check.returncode == 0, check.stdout
    report = orjson.loads(check.stdout)
    assert report["records"]["decision"] == len(recs) - 2
    assert {w["kind"] for w in report["warnings"]} <= {"truncated_line"}


def test_ctrl_c_twice_abandons_the_decision_and_writes_shutdown(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    proc = _popen("--platform", "xplorer-c", "--logs", str(logs), "--realtime", "-f", "json")
    assert proc.stdin is not None
    proc.stdin.write(b"go to plant_1\ngo to cb204\n")
    proc.stdin.flush()
    _wait_for(lambda: len(list(logs.glob("*.jsonl"))) == 1 and _lines(_only_log(logs)) >= 2)
    time.sleep(0.5)  # resolving takes microseconds: the robot is now driving (about 50 s)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert b"stopping after this decision" in err
    recs = records(_only_log(logs))
    assert [r["_type"] for r in recs] == [
        "session_start",
        "navigator_startup",
        "decision",
        "shutdown",
    ]
    aborted, shutdown = recs[2], recs[3]
    assert aborted["nav_outcome"] == "aborted" and aborted["node_id"] == 21
    assert 0.5 < aborted["timing"]["nav_total_s"] < 10
    assert shutdown["reason"] == "interrupted" and shutdown["decisions"] == 1
    assert orjson.loads(out)["stop_reason"] == "interrupted"
    assert run_cli("validate", str(logs)).returncode == 0


def test_two_platforms_one_logs_dir_one_digest(tmp_path: Path) -> None:
    mission = tmp_path / "mission.txt"
    mission.write_text("\n".join(MISSION * 25) + "\n")
    logs = tmp_path / "logs"
    before = DIGEST_B.read_bytes()
    common = ["--logs", str(logs), "--digest", str(DIGEST_B), "--file", str(mission), "-q"]
    # Two runs of one platform too: they must still get separate files. (A list: a dict keyed
    # by platform kept only the last xplorer-c run, and the test read its sibling's log before
    # that process had finished.)
    procs = [
        _popen("--platform", p, "--seed", str(i), *common)
        for i, p in enumerate(["xplorer-b", "xplorer-c", "xplorer-c"])
    ]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    files = sorted(logs.glob("audit_*.jsonl"))
    assert len(files) == 3
    by_platform: dict[str, int] = {}
    for f in files:
        recs = records(f)  # each line is one whole record: nothing interleaved
        platforms = {r["platform_id"] for r in recs}
        assert len(platforms) == 1
        (pid,) = platforms
        by_platform[pid] = by_platform.get(pid, 0) + 1
        assert [r["_type"] for r in recs].count("decision") == 200
        assert [r["_seq"] for r in recs[1:]] == list(range(202))
        sid = recs[0]["session_id"]
        assert f.name == f"audit_{sid}.jsonl" and all(r.get("session_id", sid) == sid for r in recs)
    assert by_platform == {"xplorer-b": 1, "xplorer-c": 2}
    assert run_cli("validate", str(logs)).returncode == 0
    assert DIGEST_B.read_bytes() == before


def test_interactive_prompt_on_a_terminal(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    leader, follower = pty.openpty()
    proc = _popen("--platform", "xplorer-b", "--logs", str(logs), stdin=follower)
    os.close(follower)
    seen = b""
    assert proc.stderr is not None
    err_fd = proc.stderr.fileno()

    def read_until(token: bytes) -> None:
        nonlocal seen
        deadline = time.monotonic() + 30
        while token not in seen and time.monotonic() < deadline:
            ready, _, _ = select.select([err_fd], [], [], 0.1)
            if ready:
                seen += os.read(err_fd, 4096)
        assert token in seen, seen

    read_until(b"instruction> ")
    os.write(leader, b"go to cb204\n")
    read_until(b"[1] 'go to cb204' -> cb204 (node 5)")
    os.write(leader, b"quit\n")
    proc.communicate(timeout=60)
    os.close(leader)
    assert proc.returncode == 0
    recs = records(_only_log(logs))
    assert [r["_type"] for r in recs] == [
        "session_start",
        "navigator_startup",
        "decision",
        "shutdown",
    ]
    assert recs[2]["instruction"] == "go to cb204"


def _one_line_error(done: Ran, code: int, *needles: str) -> None:
    assert done.returncode == code, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    for n in needles:
        assert n in lines[0], lines[0]


def test_nav2_without_ros_says_what_to_install(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    done = run_cli(
        "run", "--platform", "xplorer-b", "--backend", "nav2", "--logs", str(logs), stdin=""
    )
    _one_line_error(done, 2, "rclpy", "ros-jazzy-rclpy", "ros-jazzy-nav2-msgs")
    assert not logs.exists()


def test_unreachable_bridge_is_one_line(tmp_path: Path) -> None:
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    logs = tmp_path / "logs"
    done = run_cli(
        "run", "--platform", "xplorer-b", "--backend", "bridge", "--logs", str(logs),
        "--bridge-url", f"http://127.0.0.1:{port}", "--robot-timeout", "1", stdin="go to cb204\n",
    )  # fmt: skip
    # exit 3: a failure outside the program (the robot is unreachable), not a usage error
    _one_line_error(done, 3, f"robot at http://127.0.0.1:{port}: GET /pose", "cannot connect")
    assert not logs.exists()


BAD_OPTIONS = [
    (["--platform", "xplorer b!"], "--platform 'xplorer b!'"),
    (["--platform", "x", "--vlm", "bogus"], "--vlm bogus: unknown VLM"),
    (["--platform", "x", "--miss-prob", "1.5"], "--miss-prob 1.5"),
    (["--platform", "x", "--start", "1,nope"], "--start '1,nope'"),
    (["--platform", "x", "--file", "none.txt"], "none.txt: cannot read"),
    (["--platform", "x", "--backend", "bridge"], "--backend bridge needs --bridge-url"),
    (["--platform", "x", "--bridge-path", "odom=/odom"], "--bridge-path 'odom=/odom'"),
]


@pytest.mark.parametrize(("extra", "needle"), BAD_OPTIONS)
def test_bad_options_are_one_line_each(
    extra: list[str],
    needle: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    # In-process through the same entry point as the console script: main() and its one-line
    # error handling, without a Python start-up per case.
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["sasctl", "run", "--logs", "logs", *extra])
    monkeypatch.setattr(sys, "stdin", io.StringIO(""))
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert needle in lines[0]
    assert not (tmp_path / "logs").exists()


def test_sim_logs_flow_through_extract_digest_and_stats(tmp_path: Path) -> None:
    logs, mem = tmp_path / "logs", tmp_path / "mem"
    for seed, platform in enumerate(["xplorer-b", "xplorer-c"]):
        opts = RunOptions(
            platform_id=platform,
            logs_dir=logs,
            digest=DIGEST_B,
            robot=BackendOptions(platform_id=platform, seed=seed),
        )
        run_session(opts, MISSION * 3)
    assert validate_paths([logs]).valid
    ext = run_cli("extract", str(logs), "--memory", str(mem), "--platforms", "xplorer-b,xplorer-c")
    assert ext.returncode == 0, ext.stderr
    m5 = [orjson.loads(x) for x in (mem / "M5_task_history.jsonl").read_bytes().splitlines()]
    assert len(m5) == 2 * 3 * len(MISSION)
    assert {r["platform_id"] for r in m5} == {"xplorer-b", "xplorer-c"}
    m1 = {
        r["obj_id"]: r
        for r in map(orjson.loads, (mem / "M1_environment.jsonl").read_bytes().splitlines())
    }
    assert m1["restroom_men"]["visit_count"] > 0  # "go to toilet m" and the M3 break preference
    assert (mem / "M4_xplorer-b.jsonl").is_file() and (mem / "M4_xplorer-c.jsonl").is_file()
    dig = run_cli("digest", "--memory", str(mem), "--format", "json")
    assert dig.returncode == 0, dig.stderr
    assert orjson.loads(dig.stdout)["md5"]
    funnel = run_cli("stats", "funnel", str(logs), "--format", "json")
    assert funnel.returncode == 0, funnel.stderr
    rows = orjson.loads(funnel.stdout)
    logged = next(r for r in rows if r["row_type"] == "logged_decisions")
    assert logged["total"] == 2 * 3 * len(MISSION)
    classified = sum(r["total"] for r in rows if r["row_type"] == "scenario_classified")
    assert 0 < classified < logged["total"]


def test_non_utf8_stdin_line_stops_cleanly_after_the_good_ones(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    res = subprocess.run(
        [sys.executable, "-m", "sasctl", "run", "--platform", "xp", "--logs", str(logs), "-q"],
        input=b"go to cb204\ngo to cb\xff204\ngo to node 7\n",
        capture_output=True,
        cwd=ROOT,
        timeout=120,
    )
    assert res.returncode == 2
    assert b"<stdin>:2: not UTF-8" in res.stderr and b"Traceback" not in res.stderr
    report = validate_paths([logs])
    assert report.valid
    assert report.records["decision"] == 1 and report.records["shutdown"] == 1
