"""Extract the README's `$ command` blocks and run them as a user would, in one shell.

A block is a fenced code block whose lines start with `$ `; the lines after a command up to the
next one are its shown output (`…` elides lines). A command runs in a scratch directory where
`fixtures/` is the repository's, with `sasctl` on PATH. It must exit 0, or non-zero when its
shown output has an `error:` line; every shown output line must appear in what it printed, with
numbers masked (timings differ run to run). A command ending in `&` runs in the background
until the tour ends; the next command starts once it has printed its first line. The fake
Ollama's fixed port in the README is swapped for a free one, so parallel test runs never meet.
"""

from __future__ import annotations

import re
import socket
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

FENCE = "```"
PORT = "11435"  # the README's fixed `--port`
NUMBER = re.compile(r"\d+(?:[.,]\d+)*")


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
                text = text[:-1] + "\n" + lines[i]
                i += 1
            current = Command(start, text)
            found.append(current)
        elif current is not None and raw.strip() not in ("", "…"):
            current.shown.append(raw)
    return found


def mask(line: str) -> str:
    """A line with every number replaced, and trailing spaces dropped."""
    return NUMBER.sub("0", line).rstrip()


def free_port() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return str(s.getsockname()[1])


def script(cmds: list[Command], port: str, outdir: Path) -> str:
    """One bash script running every command, each one's output and exit code to files."""
    parts = ["set -u", "trap 'kill $(jobs -p) 2>/dev/null' EXIT"]
    for n, c in enumerate(cmds):
        text = c.text.replace(PORT, port)
        out = outdir / f"{n}.out"
        if c.background:
            parts.append(f"( {text.rstrip()[:-1]} ) > {out} 2>&1 &")
            parts.append(
                f"for _ in $(seq 300); do [ -s {out} ] && break; sleep 0.1; done; echo 0 > "
                f"{outdir / f'{n}.rc'}"
            )
        else:
            parts.append(f"( {text}\n) > {out} 2>&1 < /dev/null; echo $? > {outdir / f'{n}.rc'}")
    return "\n".join(parts) + "\n"


def run_tour(readme: Path, fixtures: Path, work: Path) -> list[str]:
    """Run the tour in `work`; the problems found (empty: the README is true)."""
    cmds = commands(readme)
    port = free_port()
    (work / "fixtures").symlink_to(fixtures)
    outdir = work / ".tour"
    outdir.mkdir()
    env_path = f"{Path(sys.executable).parent}:/usr/bin:/bin"
    subprocess.run(
        ["bash", "-c", script(cmds, port, outdir)],
        cwd=work,
        env={"PATH": env_path, "HOME": str(work), "SASCTL_CONFIG": "none", "LC_ALL": "C.UTF-8"},
        timeout=600,
        check=False,
    )
    problems: list[str] = []
    for n, c in enumerate(cmds):
        where = f"README.md:{c.line}: $ {c.text.splitlines()[0]}"
        rc_file = outdir / f"{n}.rc"
        if not rc_file.exists():
            problems.append(f"{where}: did not run")
            continue
        rc = int(rc_file.read_text() or "1")
        printed = (outdir / f"{n}.out").read_text(encoding="utf-8", errors="replace")
        if c.background:
            continue
        if (rc != 0) != c.fails:
            problems.append(f"{where}: exit {rc}\n{printed}")
            continue
        got = {mask(line.replace(port, PORT)) for line in printed.splitlines()}
        for s in c.shown:
            if mask(s) not in got:
                problems.append(f"{where}: shown line not printed: {s!r}\n--- printed:\n{printed}")
                break
    return problems
