"""`sasctl stats report --html`: the report as one self-contained page.

The page is made from the Markdown report (one source of truth for every number and sentence),
with the figures inlined as SVG, every `log.jsonl:LINE` reference turned into a link to that
log, and an evidence section listing, for each protocol selection, the decision records its
numbers were computed from (each a link to file and line). No script, no external resource:
the page opens from a file system, offline, in any browser.
"""

from __future__ import annotations

import html
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import polars as pl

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


def _table(lines: Sequence[str], base: Path) -> str:
    head, rows = _cells(lines[0]), [_cells(ln) for ln in lines[2:]]
    th = "".join(f"<th>{_inline(c, base)}</th>" for c in head)
    trs = "".join(
        "<tr>" + "".join(f"<td>{_inline(c, base)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{th}</tr></thead><tbody>{trs}</tbody></table>\n"


def _svg(path: Path) -> str:
    return SVG_PROLOG.sub("", path.read_text(encoding="utf-8"), count=1)


def markdown_html(md: str, figures: Mapping[str, Path], base: Path) -> str:
    """The report's Markdown (headings, pipe tables, lists, paragraphs, images) as HTML.

    `figures` maps an image path of the Markdown to the SVG to inline in its place.
    """
    out: list[str] = []
    lines = md.splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i]
        if not ln.strip() or CAPTION.match(ln.strip()):
            i += 1
        elif ln.startswith("#"):
            level = len(ln) - len(ln.lstrip("#"))
            text = ln[level:].strip()
            slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
            out.append(f'<h{level} id="{slug}">{_inline(text, base)}</h{level}>\n')
            i += 1
        elif ln.startswith("|"):
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            out.append(_table(lines[i:j], base))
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
        frame = sel.apply(a.decisions).select(EVIDENCE_COLUMNS).sort("file", "line")
        parts.append(
            f'<h3 id="evidence-{anchor}">{html.escape(what)}: {html.escape(sel.describe())} '
            f"(n = {frame.height})</h3>\n"
        )
        parts.append(_records(frame, base))
    return "".join(parts)


def _records(frame: pl.DataFrame, base: Path) -> str:
    head = "".join(f"<th>{c}</th>" for c in ("record", *EVIDENCE_COLUMNS[2:]))
    rows = []
    for r in frame.iter_rows(named=True):
        src = f"{r['file']}:{r['line']}"
        cells = [f'<a href="{_href(r["file"], base)}">{html.escape(src)}</a>']
        cells += [html.escape("" if r[c] is None else str(r[c])) for c in EVIDENCE_COLUMNS[2:]]
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>\n"


def render_html(md: str, res: Results, figs: Sequence[FigureFile], out_dir: Path) -> str:
    """The whole page: the report, figures inlined, then the evidence section."""
    figures = {
        f"figures/{p.with_suffix('.png').name}": p
        for f in figs
        for p in f.files
        if p.suffix == ".svg"
    }
    title = html.escape(md.splitlines()[0].lstrip("# ").strip() if md else "sasctl report")
    body = markdown_html(md, figures, out_dir) + evidence_html(res, out_dir)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{title}</title>"
        f"<style>{CSS}</style></head><body>\n{body}</body></html>\n"
    )
