"""Shared test fixtures: repository paths and a CLI runner."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"
DATASET = FIXTURES / "dataset" / "data"
GOLDEN = FIXTURES / "golden"
MEMORY = DATASET / "memory"
# Sessions A-C, the logs the paper's numbers and the published memory files come from; data/
# also holds session E (schema 2.1, August 2026), which those tests must not silently absorb.
AC_LOGS = str(DATASET / "session_[abc]")
SESSION_E = DATASET / "session_e"


def pytest_configure(config: pytest.Config) -> None:
    """The semantic step caches its optimised model under XDG_CACHE_HOME: not the user's here."""
    import os
    import tempfile

    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="sasctl-test-cache-")


def pytest_unconfigure(config: pytest.Config) -> None:
    import os
    import shutil

    shutil.rmtree(os.environ.get("XDG_CACHE_HOME", ""), ignore_errors=True)


@pytest.fixture(autouse=True)
def _no_user_config(monkeypatch: pytest.MonkeyPatch) -> None:
    """Hermetic runs: no developer's ~/.config/sasctl or SASCTL_* leaks into a test."""
    import os

    for var in [v for v in os.environ if v.startswith("SASCTL_")]:
        monkeypatch.delenv(var)
    monkeypatch.setenv("SASCTL_CONFIG", "none")


@pytest.fixture
def dataset() -> Path:
    """The public dataset's data/ directory (sessions A-C, memory, digests)."""
    return DATASET


@dataclass(frozen=True)
class Ran:
    """What a CLI run produced (the attribute names of subprocess.CompletedProcess)."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(*args: str, stdin: str | None = None, cwd: Path | None = None) -> Ran:
    """Run the real `sasctl` entry point in-process (fast): exit code, stdout, stderr.

    The streams are byte-backed text wrappers, as a pipe is (so `.buffer` exists and nothing
    is a terminal); `cwd` is entered for the run. True end-to-end runs (signals, two
    processes, a terminal) spawn `python -m sasctl` themselves.
    """
    import io
    import os
    from unittest import mock

    from sasctl.cli import main

    def stream(data: bytes = b"") -> io.TextIOWrapper:
        return io.TextIOWrapper(io.BytesIO(data), encoding="utf-8", newline=None)

    out, err = stream(), stream()
    fin = stream((stdin or "").encode())
    code = 0
    here = Path.cwd()
    os.chdir(cwd or ROOT)
    try:
        with (
            mock.patch.object(sys, "stdout", ThisThread(out, sys.stdout)),
            mock.patch.object(sys, "stderr", ThisThread(err, sys.stderr)),
            mock.patch.object(sys, "stdin", fin),
        ):
            try:
                main(list(args))
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
    finally:
        os.chdir(here)
    ran = Ran(code, _text(out), _text(err))
    check_json_output(args, ran)
    return ran


GROUPS = ("env", "vlm", "stats", "config")
JSON_LINES = ("resolve", "monitor")  # commands whose --format json is JSON Lines


def output_schema(args: tuple[str, ...]) -> str | None:
    """The schemas/ name of what `sasctl ARGS --format json` prints (None: no JSON asked)."""
    words = list(args)
    json_asked = any(
        a in ("--format", "-f") and i + 1 < len(words) and words[i + 1] == "json"
        for i, a in enumerate(words)
    )
    if not json_asked or not words:
        return None
    name = words[0] if words[0] not in GROUPS else f"{words[0]}_{words[1]}"
    if name == "digest" and "--diff" in words:
        name = "digest_diff"
    return name.replace("-", "_")


JSON_LINES = frozenset({"resolve", "monitor"})  # the documented JSON Lines outputs


def check_json_output(args: tuple[str, ...], ran: Ran) -> None:
    """Every `--format json` output a test sees must fit its published schema (schemas/)."""
    name = output_schema(args)
    if name is None or ran.returncode not in (0, 1) or not ran.stdout.strip():
        return
    import json

    from jsonschema import Draft202012Validator

    path = ROOT / "schemas" / f"{name}.json"
    assert path.exists(), f"no schema for `sasctl {' '.join(args)}`: add schemas/{name}.json"
    validator = Draft202012Validator(json.loads(path.read_text()))
    docs = (
        [json.loads(line) for line in ran.stdout.splitlines() if line.strip()]
        if name in JSON_LINES  # one object per instruction / per event
        else [json.loads(ran.stdout)]
    )
    for doc in docs:
        errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.path))
        assert not errors, f"schemas/{name}.json: {errors[0].json_path}: {errors[0].message}"


class ThisThread:
    """A stream that captures the writes of the thread that made it; other threads' (a test
    server of an earlier test still finishing a request) go where they would have gone."""

    def __init__(self, captured: Any, other: Any) -> None:
        import threading

        self._owner = threading.get_ident()
        self._captured = captured
        self._other = other

    def _target(self) -> Any:
        import threading

        return self._captured if threading.get_ident() == self._owner else self._other

    def write(self, text: str) -> int:
        return int(self._target().write(text))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._target(), name)


def _text(stream: object) -> str:
    import io

    assert isinstance(stream, io.TextIOWrapper)
    stream.flush()
    raw = stream.buffer
    assert isinstance(raw, io.BytesIO)
    return raw.getvalue().decode("utf-8", errors="replace")
