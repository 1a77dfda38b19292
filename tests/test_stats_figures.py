"""Figures: byte-stable, both formats, labelled axes, the colour-blind-safe palette."""

from __future__ import annotations

from pathlib import Path

from sasctl.stats import figures
from tests.stats_helpers import dataset_analysis, dataset_results


def test_figure_files_are_byte_identical_across_runs(tmp_path: Path) -> None:
    le = dataset_results().learning
    assert le is not None
    a = figures.save(figures.learning_figure(le), tmp_path / "a", "f", "cap")
    b = figures.save(figures.learning_figure(le), tmp_path / "b", "f", "cap")
    assert [p.name for p in a.files] == ["f.png", "f.svg"]
    for pa, pb in zip(a.files, b.files, strict=True):
        assert pa.read_bytes() == pb.read_bytes()


def test_svg_has_axis_labels_units_and_okabe_ito_colours(tmp_path: Path) -> None:
    r = dataset_results()
    assert r.latency and r.transfer
    svg = figures.save(figures.latency_figure(dataset_analysis(), r.latency), tmp_path, "l", "c")
    text = svg.files[1].read_text()
    assert "time per decision (ms, log scale)" in text
    assert "102,923×" in text
    out = figures.save(figures.outcome_figure(r.transfer), tmp_path, "o", "c").files[1].read_text()
    assert "semantic accuracy 41/41, navigation completion 36/41" in out
    assert figures.GREEN.lower() in out.lower() and figures.VERMILLION.lower() in out.lower()
    assert "<dc:date>" not in out  # no timestamp: same inputs, same bytes
