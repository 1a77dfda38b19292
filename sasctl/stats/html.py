"""`sasctl stats report --html`: the report as one self-contained page.

The page is made from the Markdown report (one source of truth for every number and sentence),
with the figures inlined as SVG, every `log.jsonl:LINE` reference turned into a link to that
log, an evidence section listing, for each protocol selection, the decision records its
numbers were computed from (each a link to file and line), and every number in a table a link
to the list of the records it was computed from (stats/evidence.py; one <details> per distinct
record set). No script, no external resource:
the page opens from a file system, offline, in any browser.
"""

from __future__ import annotations

import html
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import polars as pl

from sasctl.stats import tables
from sasctl.stats.data import count, first_in_log_order, in_log_order
from sasctl.stats.evidence import RowEvidence, read_evidence, table_evidence
from sasctl.stats.figures import FigureFile
from sasctl.stats.results import Results

CSS = """
body{font:15px/1.45 system-ui,-apple-system,"Segoe UI",sans-serif;max-width:72rem;margin:2rem auto;
padding:0 1rem;color:#1a1a1a}
h1{font-size:1.6rem}h2{margin-top:2.2rem;border-bottom:1px solid #ccc}h3{margin-top:1.4rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:13px}
th,td{border:1px solid #bbb;padding:.2rem .45rem;text-align:left;vertical-align:top}
th{background:#f0f0f0}tr:nth-child(even) td{background:#fafafa}
figure{margin:1rem 0}figure svg{max-width:100%;height:auto}figcaption{font-style:italic}
code{background:#f4f4f4;padding:0 .2rem}a{color:#0b5cad}
"""
# `path/to/log.jsonl:12` as the tables print their sources.
SOURCE = re.compile(r"(?<![\w/.-])([\w./-]+\.jsonl):(\d+)")
IMAGE = re.compile(r"^!\[([^\]]*)\]\(([^)]+)\)$")
# The Markdown's caption line under a figure; the page's <figcaption> replaces it.
CAPTION = re.compile(r"^\*[^*]+\* \(\[SVG\]\([^)]+\)\)$")
SVG_PROLOG = re.compile(r"^\s*(<\?xml[^>]*\?>\s*)?(<!DOCTYPE[^>]*>\s*)?", re.S)


def _href(file: str, base: Path) -> str:
    """A link to a log, relative to the page, so the report directory can move with the logs."""
    rel = os.path.relpath(Path(file).resolve(), base.resolve())
    return html.escape(Path(rel).as_posix(), quote=True)


def _inline(text: str, base: Path) -> str:
    out = html.escape(text, quote=False)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    out = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", out)
    out = re.sub(r"(?<!\*)\*([^*\s][^*]*)\*(?!\*)", r"<em>\1</em>", out)
    out = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', out)

    def link(m: re.Match[str]) -> str:
        return f'<a href="{_href(m.group(1), base)}" title="line {m.group(2)}">{m.group(0)}</a>'

    return SOURCE.sub(link, out)


def _cells(line: str) -> list[str]:
    body = line.strip().strip("|")
    return [c.replace("\\|", "|").strip() for c in re.split(r"(?<!\\)\|", body)]


# Columns that name or describe a row rather than report a number computed from records (the
# paper's own numbers included); every other cell with a digit links to its records.
TEXT_COLUMNS = frozenset(
    "row_type label category instruction method navigator_version source group population "
    "session test variables quantity where paper nav_outcome".split()
)
# A report heading -> the table_evidence key of the table under it.
SECTIONS = (
    ("Inclusion funnel", "funnel"),
    ("Fast-path rate", "fastpath"),
    ("Table 10", "learning"),
    ("Table 11", "transfer"),
    ("Latency", "latency"),
    ("Table 12", "concurrent"),
    ("Table 13", "tests"),
    ("Rates with", "rates"),
)


def is_number_cell(column: str, text: str) -> bool:
    """A cell that reports a number (and so links to the records it was computed from)."""
    textual = column in TEXT_COLUMNS or column.endswith((" instruction", " outcome"))
    return not textual and any(ch.isdigit() for ch in text)


@dataclass(frozen=True)
class Listing:
    """The file:line keys of a record set in log order: all of them up to 2 x LISTED, else the
    first and the last LISTED, with the count (a fleet's row can stand for millions)."""

    n: int
    head: tuple[tuple[str, int], ...]
    tail: tuple[tuple[str, int], ...] = ()

    @property
    def omitted(self) -> int:
        """Records counted but not listed."""
        return self.n - len(self.head) - len(self.tail)


def listing(plan: pl.LazyFrame, *columns: str) -> tuple[int, pl.DataFrame, pl.DataFrame]:
    """(count, first rows, last rows) of a plan in log order, bounded as `Listing` says."""
    n = count(plan)
    k = tables.LISTED
    if n <= 2 * k:
        return n, in_log_order(plan, *columns), pl.DataFrame()
    return n, first_in_log_order(plan, k, *columns), in_log_order(plan, *columns, last=k)


def _keys(frame: pl.DataFrame) -> tuple[tuple[str, int], ...]:
    if frame.is_empty():
        return ()
    return tuple((str(f), int(n)) for f, n in frame.select("file", "line").iter_rows())


class CellLinks:
    """Anchors for the record sets behind table cells, numbered in order of first use."""

    def __init__(
        self, plan: pl.LazyFrame, per: Mapping[str, list[RowEvidence]], fallback: RowEvidence
    ) -> None:
        self.plan = plan
        self.per = per
        self.fallback = fallback
        self.anchors: dict[tuple[str, Listing], str] = {}
        self.lists: list[tuple[str, str, Listing]] = []  # (anchor, summary, records)
        self.found: dict[bytes, Listing] = {}  # by filter: one query per distinct record set

    def table(self, heading: str, rows: int) -> list[RowEvidence]:
        """The evidence of each body row of the table under `heading`."""
        key = next((k for prefix, k in SECTIONS if heading.startswith(prefix)), None)
        found = self.per.get(key, []) if key else []
        # A table the evidence does not describe row by row: its numbers come from the records
        # read, and the list says so.
        return found if len(found) == rows else [self.fallback] * rows

    def records(self, where: pl.Expr) -> Listing:
        """The listing of the decisions `where` keeps (queried once per distinct filter)."""
        key = where.meta.serialize()
        got = self.found.get(key)
        if got is None:
            n, head, tail = listing(self.plan.filter(where))
            got = self.found[key] = Listing(n, _keys(head), _keys(tail))
        return got

    def anchor(self, heading: str, row: str, ev: RowEvidence, column: str) -> str:
        """The id of the list of records behind one cell (one list per distinct record set)."""
        records = self.records(ev.of(column))
        own = column in ev.cells and records != self.records(ev.records)
        what = ev.what or f"{heading}, {row}" + (f", {column}" if own else "")
        found = self.anchors.get((what, records))
        if found is None:
            found = self.anchors[(what, records)] = f"records-{len(self.anchors) + 1}"
            self.lists.append((found, f"{what}: {records.n} records", records))
        return found

    def html(self, base: Path) -> str:
        """The lists, after the report: each a <details> of file:line links."""
        parts = ['<h2 id="cell-records">Records behind each number</h2>\n']
        for anchor, summary, records in self.lists:

            def item(f: str, n: int) -> str:
                return (
                    f'<li><a href="{_href(f, base)}" title="line {n}">'
                    f"{html.escape(f'{f}:{n}')}</a></li>"
                )

            items = "".join(item(f, n) for f, n in records.head)
            if records.omitted:
                items += f"<li>… {records.omitted:,} more records, not listed</li>"
                items += "".join(item(f, n) for f, n in records.tail)
            parts.append(
                f'<details id="{anchor}"><summary>{html.escape(summary)}</summary>'
                f"<ol>{items}</ol></details>\n"
            )
        return "".join(parts)


def _td(column: str, text: str, base: Path, link: Callable[[str], str] | None) -> str:
    inner = _inline(text, base)
    if link is not None and is_number_cell(column, text) and "<a " not in inner:
        inner = f'<a href="#{link(column)}">{inner}</a>'
    return f"<td>{inner}</td>"


def _table(lines: Sequence[str], base: Path, heading: str, links: CellLinks | None) -> str:
    head, rows = _cells(lines[0]), [_cells(ln) for ln in lines[2:]]
    th = "".join(f"<th>{_inline(c, base)}</th>" for c in head)
    evidence = links.table(heading, len(rows)) if links else [None] * len(rows)
    trs = []
    for r, ev in zip(rows, evidence, strict=True):
        link = None
        if links is not None and ev is not None:
            label = " ".join(c for c in r[:2] if c)[:80] or "row"

            def link(column: str, ev: RowEvidence = ev, label: str = label) -> str:
                return links.anchor(heading, label, ev, column)

        cells = "".join(_td(c, t, base, link) for c, t in zip(head, r, strict=False))
        trs.append(f"<tr>{cells}</tr>")
    return f"<table><thead><tr>{th}</tr></thead><tbody>{''.join(trs)}</tbody></table>\n"


def _svg(path: Path) -> str:
    return SVG_PROLOG.sub("", path.read_text(encoding="utf-8"), count=1)


def markdown_html(
    md: str, figures: Mapping[str, Path], base: Path, links: CellLinks | None = None
) -> str:
    """The report's Markdown (headings, pipe tables, lists, paragraphs, images) as HTML.

    `figures` maps an image path of the Markdown to the SVG to inline in its place; with
    `links`, every number in a table links to the records it was computed from.
    """
    out: list[str] = []
    lines = md.splitlines()
    heading = ""
    i = 0
    while i < len(lines):
        ln = lines[i]
        if not ln.strip() or CAPTION.match(ln.strip()):
            i += 1
        elif ln.startswith("#"):
            level = len(ln) - len(ln.lstrip("#"))
            text = ln[level:].strip()
            heading = text
            slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
            out.append(f'<h{level} id="{slug}">{_inline(text, base)}</h{level}>\n')
            i += 1
        elif ln.startswith("|"):
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            out.append(_table(lines[i:j], base, heading, links))
            i = j
        elif (m := IMAGE.match(ln.strip())) is not None:
            svg = figures.get(m.group(2))
            if svg is not None:
                out.append(
                    f"<figure>{_svg(svg)}<figcaption>{html.escape(m.group(1))}</figcaption></figure>\n"
                )
            i += 1
        elif re.match(r"^(- |\d+\. )", ln):
            tag = "ul" if ln.startswith("- ") else "ol"
            items = []
            while i < len(lines) and re.match(r"^(- |\d+\. )", lines[i]):
                items.append(re.sub(r"^(- |\d+\. )", "", lines[i]))
                i += 1
            out.append(
                f"<{tag}>" + "".join(f"<li>{_inline(t, base)}</li>" for t in items) + f"</{tag}>\n"
            )
        else:
            para = []
            while (
                i < len(lines)
                and lines[i].strip()
                and not re.match(r"^(#|\||- |\d+\. |!\[)", lines[i])
            ):
                para.append(lines[i])
                i += 1
            if not para:  # a line no block claims (e.g. an image of an unknown figure)
                para.append(lines[i])
                i += 1
            out.append(f"<p>{_inline(' '.join(para), base)}</p>\n")
    return "".join(out)


EVIDENCE_COLUMNS = ("file", "line", "instruction", "resolution_method", "node_id", "nav_outcome")


def evidence_html(res: Results, base: Path) -> str:
    """Per protocol selection: the decision records behind its numbers, linked to file:line."""
    a = res.analysis
    groups = []
    if res.learning:
        groups.append(("learning", "Table 10 / Fig. 8", res.learning.selection))
    if res.transfer:
        groups.append(("transfer", "Table 11 / Figs. 9, 11", res.transfer.selection))
    if res.latency:
        groups.append(("latency-l3b", "Fig. 10, L3b side", res.latency.l3b.selection))
        groups.append(("latency-l3a", "Fig. 10, L3a side", res.latency.l3a.selection))
    parts = ['<h2 id="evidence">Evidence: the records behind the numbers</h2>\n']
    for anchor, what, sel in groups:
        n, first, last = listing(sel.apply(a.decisions), *EVIDENCE_COLUMNS)
        parts.append(
            f'<h3 id="evidence-{anchor}">{html.escape(what)}: {html.escape(sel.describe())} '
            f"(n = {n})</h3>\n"
        )
        parts.append(_records(first, last, n, base))
    return "".join(parts)


def _records(first: pl.DataFrame, last: pl.DataFrame, n: int, base: Path) -> str:
    head = "".join(f"<th>{c}</th>" for c in ("record", *EVIDENCE_COLUMNS[2:]))

    def rows(frame: pl.DataFrame) -> list[str]:
        out = []
        for r in frame.iter_rows(named=True):
            src = f"{r['file']}:{r['line']}"
            cells = [f'<a href="{_href(r["file"], base)}">{html.escape(src)}</a>']
            cells += [html.escape("" if r[c] is None else str(r[c])) for c in EVIDENCE_COLUMNS[2:]]
            out.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        return out

    body = rows(first)
    if last.height:  # a selection too large to list: its first and last records
        more = n - first.height - last.height
        span = len(EVIDENCE_COLUMNS) - 1
        body.append(f'<tr><td colspan="{span}">… {more:,} more records, not listed</td></tr>')
        body += rows(last)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>\n"


def render_html(md: str, res: Results, figs: Sequence[FigureFile], out_dir: Path) -> str:
    """The whole page: the report, figures inlined, then the evidence section."""
    figures = {
        f"figures/{p.with_suffix('.png').name}": p
        for f in figs
        for p in f.files
        if p.suffix == ".svg"
    }
    title = html.escape(md.splitlines()[0].lstrip("# ").strip() if md else "sasctl report")
    links = CellLinks(res.analysis.decisions, table_evidence(res), read_evidence(res.analysis))
    body = markdown_html(md, figures, out_dir, links)
    body += evidence_html(res, out_dir) + links.html(out_dir)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{title}</title>"
        f"<style>{CSS}</style></head><body>\n{body}</body></html>\n"
    )
