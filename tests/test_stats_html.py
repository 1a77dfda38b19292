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


def test_the_page_is_byte_identical_across_runs(page: Path, tmp_path: Path) -> None:
    again = write_report(dataset_results(), tmp_path, report_tables, html=True)
    assert again.html is not None and again.html.read_bytes() == page.read_bytes()


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt install chromium)")
def test_chromium_renders_the_tables_and_figures(page: Path, tmp_path: Path) -> None:
    assert CHROMIUM is not None
    base = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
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
