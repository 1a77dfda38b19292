"""Extract the README's `$ command` blocks and run them as a user would, in one shell.

A block is a fenced code block whose lines start with `$ `; the lines after a command up to the
next one are its shown output (`…` elides lines). A command runs in a scratch directory where
`fixtures/` is the repository's, with `sasctl` on PATH. It must exit 0, or non-zero when its
shown output has an `error:` line; every shown output line must appear in what it printed, with
numbers masked (timings differ run to run). A command ending in `&` runs in the background
until the tour ends; the next command starts once it has printed its first line. Plain
`sasctl ...` commands run in-process (see `plain`), the rest in bash. The fake
Ollama's fixed port in the README is swapped for a free one, so parallel test runs never meet.
"""

from __future__ import annotations

import os
import re
import shlex
import socket
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

FENCE = "```"
# Slow commands run against a small input instead (their exit code is still checked; the
# output shown is the full input's, asserted by the test named here).
SMALL: dict[str, tuple[str, str, str]] = {
    "sasctl stats report fixtures/dataset/data/": (
        "fixtures/dataset/data/",
        "fixtures/dataset/data/session_c/",
        "tests/test_stats_cli.py::test_report_writes_markdown_and_figures_and_leaves_inputs_alone",
    ),
}
PORT = "11435"  # the README's fixed `--port`
NUMBER = re.compile(r"\d+(?:[.,]\d+)*")
DURATION = re.compile(r"\d+(?:[.,]\d+)*\s*(?:µs|ms|s)\b")  # 19.2 µs or 8.16 ms: a timing


@dataclass
class Command:
    """One `$ ` command of the README, the output it shows, and where it is."""

    line: int
    text: str
    shown: list[str] = field(default_factory=list)

    @property
    def background(self) -> bool:
        return self.text.rstrip().endswith("&")

    @property
    def fails(self) -> bool:
        """The README shows it failing (an `error:` line)."""
        return any(s.startswith("error:") for s in self.shown)


def commands(readme: Path) -> list[Command]:
    """Every `$ ` command in the README's fenced blocks, in order."""
    found: list[Command] = []
    inside = False
    current: Command | None = None
    lines = readme.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        raw = lines[i]
        i += 1
        if raw.startswith(FENCE):
            inside = not inside
            current = None
            continue
        if not inside:
            continue
        if raw.startswith("$ "):
            text = raw[2:]
            start = i
            while text.endswith("\\") and i < len(lines):
                text = text[:-1].rstrip() + " " + lines[i].strip()
                i += 1
            current = Command(start, text)
            found.append(current)
        elif current is not None and raw.strip() not in ("", "…"):
            current.shown.append(raw)
    return found


def mask(line: str) -> str:
    """A line with every number replaced, and trailing spaces dropped."""
    return NUMBER.sub("0", DURATION.sub("0 s", line)).rstrip()


def free_port() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return str(s.getsockname()[1])


# A command is run in-process (fast: no interpreter start, polars and scipy imported once) when
# it is `[VAR=value ...] sasctl ARGS` with at most a `printf|cat ... |` feeding its stdin;
# anything else (redirections, `&&`, background jobs) goes to bash as written.
SHELL_OPS = re.compile(r"[|&;<>`$()]")


@dataclass(frozen=True)
class Plain:
    """A command the harness can run in-process."""

    env: dict[str, str]
    args: list[str]
    feed: str | None  # a shell pipeline whose stdout is the command's stdin


def plain(text: str) -> Plain | None:
    """`text` as an in-process run, or None when it needs a shell."""
    feed = None
    head, sep, tail = text.rpartition(" | ")
    if sep and head.startswith(("printf ", "cat ")):
        feed, text = head, tail
    if SHELL_OPS.search(text):
        return None
    words = shlex.split(text)
    env = {}
    while words and "=" in words[0] and words[0].split("=")[0].isupper():
        k, _, v = words.pop(0).partition("=")
        env[k] = v
    if not words or words[0] != "sasctl":
        return None
    return Plain(env, words[1:], feed)


def run_one(c: Command, text: str, work: Path, env: dict[str, str]) -> tuple[int, str]:
    """Exit code and combined output of one foreground command."""
    from unittest import mock

    from tests.conftest import run_cli

    p = plain(text)
    if p is None:
        done = subprocess.run(
            ["bash", "-c", text], cwd=work, env=env, capture_output=True, text=True,
            stdin=subprocess.DEVNULL, timeout=300, check=False,
        )  # fmt: skip
        return done.returncode, done.stderr + done.stdout
    stdin = ""
    if p.feed is not None:
        stdin = subprocess.run(
            ["bash", "-c", p.feed], cwd=work, env=env, capture_output=True, text=True,
            timeout=60, check=True,
        ).stdout  # fmt: skip
    with mock.patch.dict("os.environ", {**p.env, "SASCTL_CONFIG": "none"}):
        ran = run_cli(*p.args, stdin=stdin, cwd=work)
    return ran.returncode, ran.stderr + ran.stdout


def run_tour(readme: Path, fixtures: Path, work: Path) -> list[str]:
    """Run the tour in `work`; the problems found (empty: the README is true)."""
    cmds = commands(readme)
    port = free_port()
    (work / "fixtures").symlink_to(fixtures)
    env = {
        "PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin",
        "HOME": str(work),
        "SASCTL_CONFIG": "none",
        "LC_ALL": "C.UTF-8",
    }
    if "PYTHONPATH" in os.environ:  # shell commands run the sasctl the in-process ones import
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    problems: list[str] = []
    background: list[subprocess.Popen[str]] = []
    try:
        for c in cmds:
            text = c.text.replace(PORT, port)
            where = f"README.md:{c.line}: $ {c.text.splitlines()[0]}"
            if c.background:
                background.append(_start(text.rstrip()[:-1], work, env))
                continue
            small = next((v for k, v in SMALL.items() if text.startswith(k)), None)
            if small is not None:
                text = text.replace(small[0], small[1], 1)
            rc, printed = run_one(c, text, work, env)
            if (rc != 0) != c.fails:
                problems.append(f"{where}: exit {rc}\n{printed}")
                continue
            if small is not None:
                continue
            got = {mask(line.replace(port, PORT)) for line in printed.splitlines()}
            missing = [s for s in c.shown if mask(s) not in got]
            if missing:
                problems.append(f"{where}: not printed: {missing[0]!r}\n--- printed:\n{printed}")
    finally:
        for proc in background:
            proc.terminate()
            proc.wait(timeout=10)
    return problems


def _start(text: str, work: Path, env: dict[str, str]) -> subprocess.Popen[str]:
    """Start a background command; return once it has printed its first line."""
    proc = subprocess.Popen(
        ["bash", "-c", f"exec {text}"], cwd=work, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True,
    )  # fmt: skip
    assert proc.stdout is not None
    proc.stdout.readline()
    return proc
