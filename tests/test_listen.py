"""`sasctl run --listen`: the mission endpoint over the simulator, end to end on loopback."""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import orjson
import pytest
from typer.testing import CliRunner

from sasctl.audit.validate import validate_paths
from sasctl.cli import app
from sasctl.errors import UsageError
from sasctl.missions.book import MissionBook
from sasctl.missions.listen import (
    MAX_BODY_BYTES,
    Listen,
    Server,
    bind,
    create_app,
    parse_listen,
    serve_missions,
    url_of,
)
from sasctl.navigate.backends import BackendOptions
from sasctl.navigate.session import RunOptions, RunSummary
from tests.conftest import ROOT
from tests.run_helpers import DIGEST_B, decisions, records, wait_until


class Running:
    """serve_missions on a thread: its URL, a stop switch, and the summary at the end."""

    def __init__(self, logs: Path, token: str | None = None) -> None:
        self.stop = threading.Event()
        self.url: str | None = None
        self.summary: RunSummary | None = None
        self.error: BaseException | None = None
        opts = RunOptions("xplorer-c", logs, digest=DIGEST_B, robot=BackendOptions(seed=7))
        listen = Listen("127.0.0.1", 0, token, 8)

        def notify(msg: str) -> None:
            m = re.search(r"listening on (http://\S+)", msg)
            if m:
                self.url = m.group(1)

        def target() -> None:
            try:
                self.summary = serve_missions(opts, listen, notify=notify, stop=self.stop)
            except BaseException as exc:
                self.error = exc

        self.thread = threading.Thread(target=target)
        self.thread.start()
        wait_until(lambda: self.url is not None or self.error is not None, "the server")
        assert self.error is None, self.error

    def finish(self) -> RunSummary:
        self.stop.set()
        self.thread.join(30)
        assert not self.thread.is_alive() and self.error is None, self.error
        assert self.summary is not None
        return self.summary


@pytest.fixture
def running(tmp_path: Path) -> Iterator[Running]:
    r = Running(tmp_path / "logs")
    try:
        yield r
    finally:
        if r.thread.is_alive():
            r.finish()


def _done(client: httpx.Client, mission_id: str) -> dict[str, Any]:
    found: dict[str, Any] = {}

    def check() -> bool:
        found.update(client.get(f"/missions/{mission_id}").json())
        return found["status"] == "done"

    wait_until(check, f"mission {mission_id}")
    return found


def test_concurrent_clients_one_mission_at_a_time(running: Running) -> None:
    instructions = ["go to cb204", "Take me to the closest plant", "go to node 99",
                    "go to a place to take a short break for personal needs",
                    "do not take me to the restroom", "go to toilet m"]  # fmt: skip
    ids: dict[str, str] = {}
    lock = threading.Lock()

    def client(k: int) -> None:
        with httpx.Client(base_url=running.url or "") as c:
            for ins in instructions[k::3]:
                r = c.post("/missions", json={"instruction": ins})
                assert r.status_code == 202, r.text
                assert r.headers["location"] == f"/missions/{r.json()['id']}"
                with lock:
                    ids[r.json()["id"]] = ins

    threads = [threading.Thread(target=client, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(ids) == [f"m{i}" for i in range(1, 7)]
    with httpx.Client(base_url=running.url or "") as c:
        done = {m: _done(c, m) for m in ids}
        health = c.get("/health").json()
    summary = running.finish()
    # each mission's record is its own instruction's, and missions ran in the order accepted
    for m, ins in ids.items():
        assert done[m]["decision"]["instruction"] == ins
        assert done[m]["decision"]["_seq"] == int(m[1:])
    # which id each instruction got depends on how the three clients interleave
    node99 = next(m for m, ins in ids.items() if ins == "go to node 99")
    assert done[node99]["decision"]["nav_outcome"] in {"blocked", "mission_complete"}
    assert health["missions"] == 6 and health["queued"] == 0
    assert health["log"] == str(summary.log_path)
    logged = decisions(summary.log_path)
    assert [d["_seq"] for d in logged] == list(range(1, 7))
    assert [done[f"m{i}"]["decision"] for i in range(1, 7)] == logged  # the same records
    assert records(summary.log_path)[-1]["reason"] == "stopped"
    assert validate_paths([summary.log_path]).valid


def _sse_events(lines: Iterator[str], n: int) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for line in lines:
        if line.startswith("data: "):
            out.append(orjson.loads(line[6:]))
            if len(out) == n:
                break
    return out


def test_stream_survives_a_client_that_disconnects(running: Running) -> None:
    url = running.url or ""
    with (
        httpx.Client(base_url=url, timeout=30) as c,
        httpx.Client(base_url=url) as post,
        c.stream("GET", "/decisions/stream") as kept,
    ):
        quitter = httpx.Client(base_url=url, timeout=30)
        opened = quitter.stream("GET", "/decisions/stream")  # held: its exit would close it
        gone = opened.__enter__()
        wait_until(lambda: post.get("/health").json()["subscribers"] == 2, "2 subscribers")
        post.post("/missions", json={"instruction": "go to cb204"})
        (first,) = _sse_events(gone.iter_lines(), 1)
        assert first["mission"] == "m1"
        quitter.close()  # the client hangs up mid-stream; the server notices and forgets it
        for ins in ("go to toilet m", "go to node 7"):
            post.post("/missions", json={"instruction": ins})
        wait_until(lambda: post.get("/health").json()["subscribers"] == 1, "the quitter to go")
        got = _sse_events(kept.iter_lines(), 3)
        assert [e["mission"] for e in got] == ["m1", "m2", "m3"]
        assert [e["decision"]["instruction"] for e in got][1:] == ["go to toilet m", "go to node 7"]
    summary = running.finish()
    assert len(decisions(summary.log_path)) == 3


def test_the_app_guards_its_door() -> None:
    book = MissionBook(max_queued=2)  # nobody takes missions from it: the queue fills
    sock = bind(Listen("127.0.0.1", 0))
    server = Server(create_app(book, "s3cret", lambda: {"platform_id": "x"}), sock)
    server.start()
    try:
        _door(book, url_of(sock))
    finally:
        server.stop()


def _door(book: MissionBook, url: str) -> None:
    with httpx.Client(base_url=url) as c:
        assert c.get("/health").status_code == 401
        bad = c.get("/health", headers={"Authorization": "Bearer nope"})
        assert bad.status_code == 401 and bad.headers["www-authenticate"] == "Bearer"
        auth = {"Authorization": "Bearer s3cret"}
        assert c.get("/health", headers=auth).json()["platform_id"] == "x"
        big = c.post("/missions", content=b"x" * (MAX_BODY_BYTES + 1), headers=auth)
        assert big.status_code == 413
        long = c.post("/missions", json={"instruction": "go " * 400}, headers=auth)
        assert long.status_code == 413
        assert c.post("/missions", content=b"{nope", headers=auth).status_code == 400
        assert c.post("/missions", json={"instruction": " "}, headers=auth).status_code == 400
        two = c.post("/missions", json={"instruction": "a\nb"}, headers=auth)
        assert two.status_code == 400
        for ins in ("go to cb204", "go to toilet m"):
            assert c.post("/missions", json={"instruction": ins}, headers=auth).status_code == 202
        full = c.post("/missions", json={"instruction": "go to cb204"}, headers=auth)
        assert full.status_code == 503 and full.headers["retry-after"] == "5"
        assert c.get("/missions/m2", headers=auth).json()["status"] == "queued"
        assert c.get("/missions/m9", headers=auth).status_code == 404
        book.close()
        assert c.get("/missions/m1", headers=auth).json()["status"] == "cancelled"
        stopping = c.post("/missions", json={"instruction": "go to cb204"}, headers=auth)
        assert stopping.status_code == 503


def test_listen_addresses() -> None:
    assert parse_listen("127.0.0.1:8765", None) == Listen("127.0.0.1", 8765)
    assert parse_listen("[::1]:0", None).loopback
    assert parse_listen("localhost:1", None).loopback
    with pytest.raises(UsageError, match="give a bearer token"):
        parse_listen("0.0.0.0:8765", None)
    assert parse_listen("0.0.0.0:8765", "t").token == "t"
    for bad in ("8765", "127.0.0.1:", "127.0.0.1:99999", ":80"):
        with pytest.raises(UsageError, match="expected HOST:PORT"):
            parse_listen(bad, None)


def test_a_taken_port_and_file_with_listen_are_usage_errors(tmp_path: Path) -> None:
    def run(*extra: str) -> BaseException | None:
        args = ["run", "--platform", "x", "--logs", str(tmp_path / "l"), *extra]
        return CliRunner().invoke(app, args).exception

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        err = run("--listen", f"127.0.0.1:{taken.getsockname()[1]}")
    assert isinstance(err, UsageError) and "cannot bind" in str(err)
    assert not (tmp_path / "l").exists()  # no log for a run that never started
    err = run("--listen", "127.0.0.1:0", "--file", "x.txt")
    assert isinstance(err, UsageError) and "cannot be used with --file" in str(err)


def test_ctrl_c_still_writes_the_shutdown_record(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sasctl", "run", "--listen", "127.0.0.1:0", "--platform",
         "xplorer-b", "--logs", str(logs), "--seed", "3", "--token", "tok", "-q"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    assert proc.stderr is not None
    try:
        url = None
        while url is None:
            line = proc.stderr.readline()
            assert line, "the server never said where it listens"
            m = re.search(r"listening on (http://\S+) \(bearer token required\)", line)
            url = m.group(1) if m else None
        auth = {"Authorization": "Bearer tok"}
        with httpx.Client(base_url=url, headers=auth) as c:
            mid = c.post("/missions", json={"instruction": "go to cb204"}).json()["id"]
            assert _done(c, mid)["decision"]["node_id"] == 5
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    (log,) = logs.glob("*.jsonl")
    last = records(log)[-1]
    assert last["_type"] == "shutdown" and last["reason"] == "interrupted"
    assert last["decisions"] == 1
    assert validate_paths([log]).valid
