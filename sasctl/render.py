"""Output shared by every command: rich tables on a terminal, JSON/CSV/Markdown for machines.

Results go to stdout, warnings and progress to stderr.
"""

from __future__ import annotations

import io
import re
import sys
from collections.abc import Sequence
from enum import StrEnum
from typing import Any

import orjson


class Format(StrEnum):
    """`--format` values."""

    table = "table"
    json = "json"
    csv = "csv"
    md = "md"


# What a terminal would act on rather than show: C0 controls but tab and newline (ESC starts a
# colour, cursor or title sequence, a lone CR overwrites the line), DEL, C1 controls, and the bidi
# overrides that display text in another order than it is stored ("Trojan source").
_CONTROL = re.compile(
    r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]"
    r"|\r(?!\n)"  # a CSV's CRLF line ends are kept; a lone CR would overwrite the line
)


def visible(text: str) -> str:
    """Text safe to print: every control character shown as its escape (`\x1b`, `\u202e`).

    For human output only; logs and `--format json` keep the exact text (JSON escapes them).
    """
    return _CONTROL.sub(lambda m: m.group().encode("unicode_escape").decode("ascii"), text)


def json_text(obj: Any) -> str:
    """Indented JSON with sorted keys (deterministic)."""
    return orjson.dumps(obj, option=orjson.OPT_INDENT_2 | orjson.OPT_SORT_KEYS).decode()


def out(text: str) -> None:
    """Write a result to stdout."""
    text = visible(text)
    sys.stdout.write(text if text.endswith("\n") else text + "\n")


def warn(text: str) -> None:
    """Write a warning (one line) to stderr."""
    sys.stderr.write(f"warning: {visible(text)}\n")


def error(text: str) -> None:
    """Write an error (one line) to stderr; the command still decides the exit code."""
    sys.stderr.write(f"error: {text}\n")


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list | tuple):
        return ", ".join(_cell(x) for x in v)
    return visible(str(v))


def table_text(
    rows: Sequence[dict[str, Any]], columns: Sequence[str], fmt: Format, title: str | None = None
) -> str:
    """Render rows as Markdown or CSV text (`--format md|csv`)."""
    if fmt is Format.csv:
        import csv  # here, not at start-up: only --format csv needs it

        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in columns])
        return buf.getvalue()
    lines = [f"### {title}", ""] if title else []
    lines.append("| " + " | ".join(columns) + " |")
    lines.append("|" + "|".join("---" for _ in columns) + "|")
    for r in rows:
        lines.append("| " + " | ".join(_cell(r.get(c)).replace("|", "\\|") for c in columns) + " |")
    return "\n".join(lines) + "\n"


def print_rows(
    rows: Sequence[dict[str, Any]], columns: Sequence[str], fmt: Format, title: str | None = None
) -> None:
    """Print rows in the requested format; `table` is a rich table."""
    if fmt is Format.json:
        out(json_text([{c: r.get(c) for c in columns} for r in rows]))
        return
    if fmt in (Format.csv, Format.md):
        out(table_text(rows, columns, fmt, title))
        return
    from rich.table import Table
    from rich.text import Text

    t = Table(title=title)
    for c in columns:
        t.add_column(c, overflow="fold")
    for r in rows:
        # Cells are data: a "[red]" in an instruction is text, not rich markup.
        t.add_row(*(Text(_cell(r.get(c))) for c in columns))
    console().print(t)


def console(stderr: bool = False) -> Any:
    """A rich Console on stdout (or stderr); piped output is not squeezed to 80 columns."""
    from rich.console import Console

    c = Console(stderr=stderr)
    return c if c.is_terminal else Console(stderr=stderr, width=160)
