"""`sasctl refresh` (§5.6): validate, back up, extract, compile, swap, diff, ledger; and an
interruption at any point leaves the previous memory directory exactly as it was."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import orjson
import pytest

import sasctl.refresh.run as run_mod
import sasctl.refresh.swap as swap_mod
from sasctl.env import default_env
from sasctl.extract import ExtractOptions
from sasctl.refresh import refresh
from sasctl.refresh.ledger import read_ledger
from sasctl.refresh.run import InvalidLogsError
from sasctl.refresh.swap import leftovers
from tests.conftest import AC_LOGS, FIXTURES, ROOT, run_cli
from tests.memory_logs import hand_logs

BROKEN = FIXTURES / "logs" / "broken" / "s14_node_id_string.jsonl"


def tree(directory: Path) -> dict[str, bytes]:
    """Every file under `directory` (relative name -> bytes)."""
    return {
        str(p.relative_to(directory)): p.read_bytes()
        for p in sorted(directory.rglob("*"))
        if p.is_file()
    }


def do_refresh(logs: list[Path], memory: Path, skip: bool = False) -> run_mod.RefreshResult:
    return refresh(logs, memory, default_env(), ExtractOptions(), skip_invalid=skip)


@pytest.fixture
def logs(tmp_path: Path) -> list[Path]:
    return hand_logs(tmp_path / "logs")


@pytest.fixture
def memory(tmp_path: Path, logs: list[Path]) -> Path:
    """A memory directory after one refresh from the hand logs, plus a user's own file."""
    mem = tmp_path / "memory"
    do_refresh(logs[:1], mem)
    (mem / "NOTES.md").write_text("kept across refreshes")
    return mem


def test_first_refresh_creates_everything(tmp_path: Path, logs: list[Path]) -> None:
    mem = tmp_path / "fresh"
    r = do_refresh(logs, mem)
    names = set(tree(mem))
    assert {"memory_digest.json", "refresh_ledger.jsonl", "M5_task_history.jsonl"} <= names
    assert {"M4_xplorer-b.jsonl", "M4_xplorer-c.jsonl"} <= names  # demultiplexed by default
    assert r.backup is None and r.entry["previous_md5"] is None
    digest = (mem / "memory_digest.json").read_bytes()
    assert r.entry["md5"] == hashlib.md5(digest).hexdigest() == r.digest.md5
    assert r.entry["size_bytes"] == len(digest) and r.entry["decisions"] == 12
    assert read_ledger(mem / "refresh_ledger.jsonl") == [r.entry]
    assert r.diff.count("promotions", "added") == 1
    assert leftovers(mem) == []


def test_second_refresh_backs_up_diffs_and_appends(memory: Path, logs: list[Path]) -> None:
    old = (memory / "memory_digest.json").read_bytes()
    old_md5 = hashlib.md5(old).hexdigest()
    r = do_refresh(logs, memory)
    assert r.backup == memory / "backups" / f"memory_digest_{old_md5[:8]}.json"
    assert r.backup.read_bytes() == old
    assert r.entry["previous_md5"] == old_md5 and r.entry["md5"] != old_md5
    assert r.entry["backup"] == f"backups/memory_digest_{old_md5[:8]}.json"
    entries = read_ledger(memory / "refresh_ledger.jsonl")
    assert len(entries) == 2 and entries[-1] == r.entry
    assert r.diff.count("promotions", "added") == 1  # "go to the male ward" (xplorer-c)
    assert (memory / "NOTES.md").read_text() == "kept across refreshes"
    assert leftovers(memory) == []


def test_rerun_on_the_same_logs_is_identical(memory: Path, logs: list[Path]) -> None:
    do_refresh(logs, memory)
    before = tree(memory)
    r = do_refresh(logs, memory)
    after = tree(memory)
    assert r.diff.identical and r.entry["changes"] == {}
    # only the ledger (one more line) and the backup of the unchanged digest are new
    same = {k for k in after if k != "refresh_ledger.jsonl" and not k.startswith("backups/")}
    assert {k: after[k] for k in same} == {k: before[k] for k in same if k in before}
    assert r.backup is not None and r.backup.read_bytes() == after["memory_digest.json"]
    assert len(read_ledger(memory / "refresh_ledger.jsonl")) == 3


def test_invalid_logs_stop_the_refresh(memory: Path, logs: list[Path]) -> None:
    before = tree(memory)
    with pytest.raises(InvalidLogsError, match=r"s14_node_id_string.jsonl:\d+: /node_id"):
        do_refresh([*logs, BROKEN], memory)
    assert tree(memory) == before and leftovers(memory) == []


def test_skip_invalid_reports_and_drops_the_records(memory: Path, logs: list[Path]) -> None:
    r = do_refresh([*logs, BROKEN], memory, skip=True)
    assert len(r.skipped) == 1 and r.skipped[0].file.endswith("s14_node_id_string.jsonl")
    assert r.entry["skipped_invalid"] == 1
    # the broken log has three decisions; the invalid one is not in M5
    m5 = (memory / "M5_task_history.jsonl").read_bytes().splitlines()
    assert r.entry["decisions"] == len(m5) == 12 + 2


def failing(exc: BaseException, after: Callable[..., Any] | None = None) -> Callable[..., Any]:
    """A stand-in for a step: optionally do the real work first, then fail."""

    def step(*args: Any, **kwargs: Any) -> Any:
        if after is not None:
            after(*args, **kwargs)
        raise exc

    return step


STEPS = [
    ("_carry_over", True),
    ("_backup", True),
    ("extract_memory", False),
    ("write_memory", True),  # half-written memory in the staging directory
    ("compile_digest", False),
    ("write_atomic", True),
    ("append_entry", True),
    ("swap_dirs", False),
]


@pytest.mark.parametrize(("step", "do_work"), STEPS)
@pytest.mark.parametrize("exc", [RuntimeError("disk on fire"), KeyboardInterrupt()])
def test_interrupted_refresh_leaves_memory_intact(
    memory: Path,
    logs: list[Path],
    monkeypatch: pytest.MonkeyPatch,
    step: str,
    do_work: bool,
    exc: BaseException,
) -> None:
    before = tree(memory)
    real = getattr(run_mod, step)
    monkeypatch.setattr(run_mod, step, failing(exc, real if do_work else None))
    with pytest.raises(type(exc)):
        do_refresh(logs, memory)
    assert tree(memory) == before
    assert leftovers(memory) == []


def test_swap_without_renameat2(
    memory: Path, logs: list[Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(swap_mod, "_exchange", lambda a, b: False)
    r = do_refresh(logs, memory)
    assert (memory / "memory_digest.json").read_bytes() == r.digest.data
    assert leftovers(memory) == []


def test_swap_fallback_rolls_back(
    memory: Path, logs: list[Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    before = tree(memory)
    monkeypatch.setattr(swap_mod, "_exchange", lambda a, b: False)
    calls = []
    real_rename = os.rename

    def rename(src: Any, dst: Any) -> None:
        calls.append((src, dst))
        if len(calls) == 2:  # the staging directory -> memory: fail
            raise OSError(28, "No space left on device")
        real_rename(src, dst)

    monkeypatch.setattr(swap_mod.os, "rename", rename)
    with pytest.raises(OSError, match="No space"):
        do_refresh(logs, memory)
    monkeypatch.setattr(swap_mod.os, "rename", real_rename)
    assert tree(memory) == before and leftovers(memory) == []


KILL = """
import os, sys
from pathlib import Path
import sasctl.refresh.run as run
from sasctl.env import default_env
from sasctl.extract import ExtractOptions
def die(*a, **k):
    os._exit(9)  # a hard kill: no cleanup, no exception handling
setattr(run, sys.argv[1], die)
run.refresh(sys.argv[3:], Path(sys.argv[2]), default_env(), ExtractOptions())
"""


@pytest.mark.parametrize("step", ["write_memory", "swap_dirs"])
def test_hard_kill_then_next_refresh_cleans_up(memory: Path, logs: list[Path], step: str) -> None:
    before = tree(memory)
    cmd = [sys.executable, "-c", KILL, step, str(memory), *map(str, logs)]
    assert subprocess.run(cmd, cwd=ROOT, check=False).returncode == 9
    assert tree(memory) == before
    assert len(leftovers(memory)) == 1  # the abandoned staging directory
    r = do_refresh(logs, memory)
    assert r.cleaned and leftovers(memory) == []


def test_cli_refresh(tmp_path: Path, logs: list[Path]) -> None:
    mem = tmp_path / "cli-memory"
    r = run_cli("refresh", AC_LOGS, "--memory", str(mem))
    assert r.returncode == 0, r.stderr
    entry = orjson.loads((mem / "refresh_ledger.jsonl").read_bytes())
    assert f"digest {entry['md5']}" in r.stdout and "ledger: appended" in r.stdout
    assert "validated 17 logs: 165 decisions used, 0 invalid records skipped" in r.stdout
    bad = run_cli("refresh", str(BROKEN), "--memory", str(mem))
    assert bad.returncode == 1 and "invalid record" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
    skip = run_cli("refresh", str(BROKEN), "--memory", str(mem), "--skip-invalid")
    assert skip.returncode == 0 and "skipped invalid record" in skip.stderr
    shutil.rmtree(mem)
