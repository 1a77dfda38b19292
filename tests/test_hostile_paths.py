"""Hostile input that needs a live filesystem state: FIFOs, devices, unreadable directories,
overlapping refreshes, all-unreadable extraction, the writer's clamping, path slugs."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path
from typing import Any

import pytest

import sasctl.refresh.run as run_mod
from sasctl.audit import read_logs
from sasctl.audit.loggable import clip_text, loggable
from sasctl.audit.validate import validate_paths
from sasctl.audit.writer import AuditWriter
from sasctl.digest.load import load_digest
from sasctl.env import default_env
from sasctl.errors import SasctlError
from sasctl.extract import ExtractOptions
from sasctl.fileio import inside, slug
from sasctl.refresh import refresh
from sasctl.refresh.swap import Busy
from sasctl.render import visible
from tests.conftest import DATASET
from tests.memory_logs import hand_logs
from tests.stats_helpers import cli


def test_a_fifo_digest_does_not_hang(tmp_path: Path) -> None:
    fifo = tmp_path / "digest.json"
    os.mkfifo(fifo)
    d = load_digest(fifo)  # opened non-blocking and refused: no writer would ever come
    assert d.status == "invalid" and "not a regular file" in (d.warning or "")


def test_dev_zero_is_not_read_to_exhaustion() -> None:
    d = load_digest(Path("/dev/zero"))
    assert d.status == "invalid" and not d.loaded


def test_a_fifo_map_does_not_hang(tmp_path: Path) -> None:
    env = tmp_path / "env"
    env.mkdir()
    for f in ("route_graph.geojson", "policy.yaml"):
        (env / f).write_bytes((default_env().files.graph.parent / f).read_bytes())
    os.mkfifo(env / "semantic_objects_static.geojson")
    ran = cli("env", "show", "--env", str(env))
    assert ran.returncode == 2 and "not a regular file" in ran.stderr


def test_an_unreadable_subdirectory_is_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # (Tests run as root here, so chmod cannot make a directory unreadable: os.walk's listing
    # of it is made to fail instead, exactly as a permission error would.)
    logs = tmp_path / "logs"
    (logs / "locked").mkdir(parents=True)
    src = DATASET / "session_c" / "audits" / "pair1_B_fire.jsonl"
    (logs / "a.jsonl").write_bytes(src.read_bytes())
    (logs / "locked" / "b.jsonl").write_bytes(src.read_bytes())
    real = os.scandir

    def scandir(path: Any = ".") -> Any:
        if Path(path).name == "locked":
            raise PermissionError(13, "Permission denied", str(path))
        return real(path)

    monkeypatch.setattr(os, "scandir", scandir)
    monkeypatch.setattr(Path, "read_bytes", _refuse_locked(Path.read_bytes))
    report = validate_paths([logs])
    assert not report.valid
    errors = [str(e) for f in report.files for e in f.errors]
    assert any("locked: cannot read directory" in e for e in errors), errors


def _refuse_locked(read: Any) -> Any:
    def wrapped(self: Path) -> bytes:
        if self.name == "locked":
            raise PermissionError(13, "Permission denied", str(self))
        data: bytes = read(self)
        return data

    return wrapped


def test_extract_over_unreadable_inputs_refuses_and_keeps_the_snapshot(tmp_path: Path) -> None:
    mem = tmp_path / "memory"
    assert cli("extract", str(DATASET / "session_c"), "--memory", str(mem)).returncode == 0
    before = {p.name: p.read_bytes() for p in mem.iterdir()}
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "a.jsonl").write_bytes(b"\xff\xfe not a log\n")
    (bad / "b.jsonl").write_bytes(b"{not json\n")
    ran = cli("extract", str(bad), "--memory", str(mem))
    assert ran.returncode == 1 and "could be read" in ran.stderr and "left unchanged" in ran.stderr
    assert len(ran.stderr.strip().splitlines()) == 1
    assert {p.name: p.read_bytes() for p in mem.iterdir()} == before


def test_overlapping_refreshes_the_second_one_waits_its_turn(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    logs = hand_logs(tmp_path / "logs")
    mem = tmp_path / "memory"
    env = default_env()
    entered, release = threading.Event(), threading.Event()
    real = run_mod.extract_memory

    def slow_extract(*args: Any, **kw: Any) -> Any:
        entered.set()
        release.wait(30)
        return real(*args, **kw)

    monkeypatch.setattr(run_mod, "extract_memory", slow_extract)
    first: list[Any] = []
    t = threading.Thread(target=lambda: first.append(refresh(logs, mem, env, ExtractOptions())))
    t.start()
    assert entered.wait(30)
    with pytest.raises(Busy, match="another `sasctl refresh`"):
        refresh(logs, mem, env, ExtractOptions())
    release.set()
    t.join(30)
    assert first and (mem / "refresh_ledger.jsonl").is_file()
    assert not [p for p in tmp_path.iterdir() if ".refresh-" in p.name]  # no staging left


def test_the_writer_never_loses_a_record(tmp_path: Path) -> None:
    deep: list[Any] = []
    cur = deep
    for _ in range(100_000):
        nxt: list[Any] = []
        cur.append(nxt)
        cur = nxt
    w = AuditWriter.create(tmp_path, "t")
    rec = {"_type": "shutdown", "timestamp": 1.0, "platform_id": "t", "n": 10**30,
           "x": float("nan"), "s": "\ud800", "deep": deep, "k": {3: "v"}}  # fmt: skip
    w.append(rec)
    w.close()
    (line,) = w.path.read_text().splitlines()
    got = json.loads(line)
    assert got["n"] == str(10**30) and got["x"] is None and got["k"] == {"3": "v"}
    assert set(got["_unrepresentable"]) >= {"/n", "/x", "/s", "/k/3"}
    assert any(p.startswith("/deep/0/0") for p in got["_unrepresentable"])
    assert read_logs([w.path]).counts == {"shutdown": 1}
    assert validate_paths([w.path]).valid  # the schema types the list of pointers
    got["_unrepresentable"] = "/n"
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "t.jsonl").write_text(json.dumps(got) + "\n")
    assert not validate_paths([tmp_path / "bad" / "t.jsonl"]).valid


def test_loggable_leaves_ordinary_records_alone() -> None:
    rec = {"a": [1, 2.5, "x", None, True], "b": {"c": -(2**63)}}
    assert loggable(rec) == (rec, [])
    assert clip_text("raw", "short") == {"raw": "short"}
    clipped = clip_text("raw", "é" * 5000)
    assert len(clipped["raw"]) == 4096 and clipped["raw_chars"] == 5000


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("../../../../tmp/x", ".._.._.._.._tmp_x"),
        ("..", "_.."),
        ("", "_"),
        ("mission_1_cb202", "mission_1_cb202"),
        ("a/b\\c\nd", "a_b_c_d"),
    ],
)
def test_slug(text: str, want: str) -> None:
    assert slug(text) == want


def test_inside_refuses_to_climb(tmp_path: Path) -> None:
    assert inside(tmp_path, "a", "b.jpg") == tmp_path / "a" / "b.jpg"
    with pytest.raises(SasctlError, match="outside"):
        inside(tmp_path, "..", "x")
    (tmp_path / "link").symlink_to("/tmp")
    with pytest.raises(SasctlError, match="outside"):
        inside(tmp_path, "link", "x")


def test_terminal_escapes_are_shown_not_obeyed() -> None:
    evil = "go to \x1b[2J\x1b]0;pwned\x07cb204\u202e\r"
    human = cli("resolve", evil)
    assert human.returncode == 0
    assert not any(c in human.stdout + human.stderr for c in "\x1b\x07\u202e\r")
    assert "\\x1b[2J" in human.stdout
    machine = cli("resolve", evil, "--format", "json")
    assert json.loads(machine.stdout)["instruction"] == evil  # the exact text, JSON-escaped
    assert visible("a\r\nb\tc") == "a\r\nb\tc"  # CSV line ends and tabs are left alone
