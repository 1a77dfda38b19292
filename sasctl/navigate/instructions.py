"""Where `sasctl run` takes instructions from: a file, piped stdin, or an interactive prompt."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import BinaryIO, TextIO

from sasctl.errors import UsageError, located

QUIT_WORDS = frozenset({"quit", "exit", ":q"})
PROMPT = "instruction> "


def _clean(line: str) -> str | None:
    # Blank lines and `#` comments let a mission file carry notes between instructions.
    text = line.strip()
    return None if not text or text.startswith("#") else text


def from_file(path: Path) -> Iterator[str]:
    """Instructions of a UTF-8 file, one per line; blank lines and `#` comments skipped.

    The file is opened now, so a missing file is an error before any log is created.
    """
    try:
        fh = path.open("rb")  # decoded line by line, so a bad byte is reported on its line
    except OSError as exc:
        raise UsageError(located(path, f"cannot read instructions ({exc.strerror})")) from None
    return _file_lines(path, fh)


def _file_lines(path: Path, fh: BinaryIO) -> Iterator[str]:
    with fh:
        yield from _instructions(str(path), fh)


def from_stream(stream: TextIO, name: str = "<stdin>") -> Iterator[str]:
    """Instructions from a pipe, taken as they arrive; a non-UTF-8 line stops with its number."""
    # stdin decodes bad bytes to lone surrogates (surrogateescape): back to the bytes read.
    yield from _instructions(name, (line.encode("utf-8", "surrogateescape") for line in stream))


def _instructions(name: str, raw_lines: Iterable[bytes]) -> Iterator[str]:
    """Decode each line strictly (a bad byte names its line) and drop blanks and comments."""
    for no, raw in enumerate(raw_lines, 1):
        try:
            line = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise UsageError(
                located(name, f"not UTF-8 (byte {exc.start + 1} of the line)", line=no)
            ) from None
        text = _clean(line)
        if text is not None:
            yield text


def ask_on_stderr(prompt: str) -> str:
    """Prompt on stderr (stdout carries results only) and read one line from stdin."""
    sys.stderr.write(prompt)
    sys.stderr.flush()
    line = sys.stdin.readline()
    if not line:
        raise EOFError
    return line


def interactive(ask: Callable[[str], str] = ask_on_stderr) -> Iterator[str]:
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
