"""`stats report --html`: one self-contained page, checked structurally (always) and rendered in
headless Chromium (when installed); figures readable, at any --dpi, and as PDF."""

from __future__ import annotations

import re
import shutil
import struct
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

from sasctl.stats import figures
from sasctl.stats.figures import FigureOptions
from sasctl.stats.report import write_report
from sasctl.views.stats import report_tables
from tests.conftest import ROOT
from tests.stats_helpers import dataset_analysis, dataset_results

CHROMIUM = next(
    (shutil.which(n) for n in ("chromium", "chromium-browser") if shutil.which(n)), None
)


class _Page(HTMLParser):
    """Tags, links and resources of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: dict[str, int] = {}
        self.hrefs: list[str] = []
        self.external: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags[tag] = self.tags.get(tag, 0) + 1
        a = dict(attrs)
        if tag == "a" and a.get("href"):
            self.hrefs.append(str(a["href"]))
        if tag in ("img", "script", "link", "iframe") or (tag == "image" and a.get("href")):
            self.external.append(tag)


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report")
    r = write_report(dataset_results(), out, report_tables, html=True)
    assert r.html == out / "report.html"
    return r.html


def test_the_page_is_self_contained_with_tables_figures_and_checks(page: Path) -> None:
    text = page.read_text()
    p = _Page()
    p.feed(text)
    assert p.external == []  # no <img>, <script>, stylesheet link or frame: one file
    assert p.tags["svg"] == 4 and p.tags["figure"] == 4  # Figs. 8-11 inlined
    assert p.tags["table"] >= 10
    for heading in ("Table 10 — learning cycle", "Table 11 — cross-robot transfer",
                    "Discrepancies", "Evidence: the records behind the numbers"):  # fmt: skip
        assert f">{heading}</h" in text
    assert "<svg" in text and "<?xml" not in text and "<!DOCTYPE svg" not in text
    assert text.count("L3b VLM versus L3a M3 time") == 1  # one caption per figure


def test_numbers_link_to_their_log_file_and_line(page: Path) -> None:
    text = page.read_text()
    links = re.findall(r'<a href="([^"]+\.jsonl)"[^>]*>([^<]+\.jsonl:\d+)</a>', text)
    assert len(links) >= 7 + 41  # Table 10's seven sources, the transfer evidence
    for href, label in links[:20]:
        target = (page.parent / href).resolve()
        assert target.is_file() and target.name == label.rsplit(":", 1)[0].rsplit("/", 1)[-1]
        line = int(label.rsplit(":", 1)[1])
        assert '"_type": "decision"' in target.read_text().splitlines()[line - 1].replace(
            '"_type":"decision"', '"_type": "decision"'
        )
    assert 'id="evidence-transfer"' in text and "(n = 41)" in text


class _Cells(HTMLParser):
    """Every table cell (with its column and heading), the ids of the page, and the file:line
    entries of each record list (a <details> with an id)."""

    def __init__(self) -> None:
        super().__init__()
        self.heading = ""
        self.section = ""  # the h2 a cell is under
        self.cells: list[tuple[str, str, str, str | None]] = []  # heading, column, text, href
        self.ids: set[str] = set()
        self.lists: dict[str, list[tuple[str, str]]] = {}  # id -> [(href, "file:line")]
        self._head: list[str] = []
        self._col = 0
        self._in: str | None = None  # "th", "td", "h", "li"
        self._text = ""
        self._href: str | None = None
        self._list: str | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(str(a["id"]))
        if tag in ("h2", "h3"):
            self._in, self._text = "h", ""
        elif tag == "tr":
            self._col = 0
        elif tag == "thead":
            self._head = []
        elif tag in ("th", "td"):
            self._in, self._text, self._href = tag, "", None
        elif tag == "details":
            self._list = str(a.get("id"))
            self.lists[self._list] = []
        elif tag == "a" and self._in in ("td", "li"):
            self._href = str(a.get("href"))
        elif tag == "li" and self._list:
            self._in, self._text, self._href = "li", "", None

    def handle_data(self, data: str) -> None:
        if self._in:
            self._text += data

    def handle_endtag(self, tag: str) -> None:
        if tag in ("h2", "h3") and self._in == "h":
            self.heading, self._in = self._text.strip(), None
            if tag == "h2":
                self.section = self.heading
        elif tag == "th":
            self._head.append(self._text.strip())
            self._in = None
        elif tag == "td" and self._in == "td" and self.section.startswith("Evidence"):
            self._in = None  # the record listings themselves, not computed numbers
            self._col += 1
        elif tag == "td" and self._in == "td":
            column = self._head[self._col] if self._col < len(self._head) else ""
            self.cells.append((self.heading, column, self._text.strip(), self._href))
            self._col += 1
            self._in = None
        elif tag == "li" and self._in == "li" and self._list:
            self.lists[self._list].append((self._href or "", self._text.strip()))
            self._in = None
        elif tag == "details":
            self._list = None


def test_every_number_in_a_table_links_to_the_records_it_was_computed_from(page: Path) -> None:
    from sasctl.stats.html import is_number_cell

    p = _Cells()
    p.feed(page.read_text())
    numbers = [c for c in p.cells if is_number_cell(c[1], c[2])]
    assert len(numbers) > 300
    lines: dict[Path, list[str]] = {}
    for heading, column, text, href in numbers:
        assert href is not None and href.startswith("#records-"), (heading, column, text)
        records = p.lists[href[1:]]  # the target exists and is a list of records
        assert href[1:] in p.ids
        if text != "0":
            assert records, (heading, column, text)
        for link, label in records:
            file, line = label.rsplit(":", 1)
            target = (page.parent / link).resolve()
            assert target == Path(file).resolve(), label
            text_lines = lines.setdefault(target, target.read_text().splitlines())
            assert '"instruction"' in text_lines[int(line) - 1], label  # a decision record
        # A count is the number of records it links to (the funnel and Table 11's n).
        if heading == "Inclusion funnel" or (heading.startswith("Table 11") and column == "n"):
            assert int(text) == len(records), (heading, column, text)


def test_the_links_name_the_right_records(page: Path) -> None:
    p = _Cells()
    p.feed(page.read_text())
    by_cell = {(h, c, t): href for h, c, t, href in p.cells}
    # Table 10's third decision is session A's audit_20260423_111403.jsonl line 5.
    href = next(
        h for (head, col, text), h in by_cell.items()
        if head.startswith("Table 10") and col == "vlm_ms" and text == "8,935"
    )  # fmt: skip
    assert href is not None
    assert [lbl.rsplit("/", 1)[-1] for _, lbl in p.lists[href[1:]]] == [
        "audit_20260423_111403.jsonl:5"
    ]
    # The latency speed-up is computed from both samples: 7 VLM times and 33 M3 resolve times.
    speedup = next(
        h for (head, col, _), h in by_cell.items()
        if head.startswith("Latency") and col == "speedup" and h
    )  # fmt: skip
    assert speedup is not None and len(p.lists[speedup[1:]]) == 40
    assert all("session_c" not in lbl for _, lbl in p.lists[speedup[1:]])


def test_the_page_is_byte_identical_across_runs(page: Path, tmp_path: Path) -> None:
    again = write_report(dataset_results(), tmp_path, report_tables, html=True)
    assert again.html is not None and again.html.read_bytes() == page.read_bytes()


NO_CHROMIUM = "chromium is not installed (make test installs it as root; apt install chromium)"


@pytest.mark.skipif(CHROMIUM is None, reason=NO_CHROMIUM)
def test_chromium_renders_the_tables_and_figures(page: Path, tmp_path: Path) -> None:
    assert CHROMIUM is not None
    # No first-run, sync, component or background traffic: the machine's network is closed, and
    # a fresh profile per run keeps runs independent.
    quiet = ["--no-first-run", "--disable-background-networking", "--disable-component-update"]
    quiet += ["--disable-sync", "--disable-quic", f"--user-data-dir={tmp_path / 'profile'}"]
    base = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", *quiet]
    dom = subprocess.run(
        [*base, "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=120
    ).stdout
    assert dom.count("<table") >= 10 and dom.count("<svg") == 4
    shot = tmp_path / "report.png"  # the screenshot: a test artefact
    subprocess.run(
        [*base, "--window-size=1280,2400", f"--screenshot={shot}", page.as_uri()],
        capture_output=True,
        timeout=120,
    )
    png = shot.read_bytes()
    width, height = struct.unpack(">II", png[16:24])
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and (width, height) == (1280, 2400)
    assert len(png) > 100_000  # a rendered page of tables and plots, not a blank frame
    artefacts = ROOT / "test-artifacts"
    if artefacts.is_dir():
        shutil.copy(shot, artefacts / "report.png")


def test_figures_are_readable_at_any_dpi_and_as_pdf(tmp_path: Path) -> None:
    r = dataset_results()
    assert r.learning and r.transfer and r.latency
    le = figures.save(figures.learning_figure(r.learning), tmp_path, "le", "c").files[1]
    svg = le.read_text()
    assert "node 9" in svg and "node 15" in svg and ">n9<" not in svg
    box = figures.save(figures.resolve_figure(dataset_analysis(), r.transfer), tmp_path, "r", "c")
    assert "n=14" in box.files[1].read_text()  # S1's box: n per box
    lat = figures.save(figures.latency_figure(dataset_analysis(), r.latency), tmp_path, "l", "c")
    assert "n=7" in lat.files[1].read_text() and "n=33" in lat.files[1].read_text()
    lo = figures.save(
        figures.outcome_figure(r.transfer), tmp_path / "lo", "o", "c", FigureOptions(75, True)
    )
    hi = figures.save(
        figures.outcome_figure(r.transfer), tmp_path / "hi", "o", "c", FigureOptions(300, True)
    )
    assert [p.suffix for p in hi.files] == [".png", ".svg", ".pdf"]
    size = [struct.unpack(">II", f.files[0].read_bytes()[16:24]) for f in (lo, hi)]
    assert size[1][0] == pytest.approx(size[0][0] * 4, rel=0.02)
    pdf = hi.files[2].read_bytes()
    assert pdf.startswith(b"%PDF") and b"CreationDate" not in pdf
    again = figures.save(
        figures.outcome_figure(r.transfer), tmp_path / "hi2", "o", "c", FigureOptions(300, True)
    )
    assert again.files[2].read_bytes() == pdf  # byte-stable
