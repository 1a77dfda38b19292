"""Where `sasctl run` takes instructions from: a file, piped stdin, or an interactive prompt."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import TextIO

from sasctl.errors import UsageError, located

QUIT_WORDS = frozenset({"quit", "exit", ":q"})
PROMPT = "instruction> "


def _clean(line: str) -> str | None:
    # Blank lines and `#` comments let a mission file carry notes between instructions.
    text = line.strip()
    return None if not text or text.startswith("#") else text


def from_file(path: Path) -> Iterator[str]:
    """Instructions of a UTF-8 file, one per line; blank lines and `#` comments skipped."""
    try:
        fh = path.open(encoding="utf-8")
    except OSError as exc:
        raise UsageError(located(path, f"cannot read instructions ({exc.strerror})")) from None
    with fh:
        no = 0
        try:
            for no, line in enumerate(fh, 1):  # noqa: B007 - `no` names the bad line below
                text = _clean(line)
                if text is not None:
                    yield text
        except UnicodeDecodeError as exc:
            raise UsageError(located(path, f"not UTF-8 ({exc.reason})", line=no + 1)) from None


def from_stream(stream: TextIO) -> Iterator[str]:
    """Instructions from a pipe, taken as they arrive."""
    for line in stream:
        text = _clean(line)
        if text is not None:
            yield text


def interactive(ask: Callable[[str], str] = input) -> Iterator[str]:
    """Prompt until EOF (Ctrl-D) or `quit`."""
    while True:
        try:
            line = ask(PROMPT)
        except EOFError:
            return
        text = _clean(line)
        if text is None:
            continue
        if text.lower() in QUIT_WORDS:
            return
        yield text


def instruction_source(file: Path | None, stdin: TextIO | None = None) -> Iterable[str]:
    """`--file`, else stdin: a prompt when it is a terminal, lines when it is a pipe."""
    if file is not None:
        if str(file) == "-":
            return from_stream(stdin or sys.stdin)
        return from_file(file)
    stream = stdin or sys.stdin
    if stream.isatty():
        return interactive()
    return from_stream(stream)
