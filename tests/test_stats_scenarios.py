"""Scenario patterns, the classified frame, and the inclusion funnel."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import orjson
import pytest

from sasctl.errors import UsageError
from sasctl.stats.scenarios import load_scenarios, parse_scenarios
from sasctl.stats.tables import funnel
from sasctl.views.stats import funnel_view
from tests.conftest import AC_LOGS, DATASET, ROOT
from tests.stats_helpers import dataset_analysis

FUNNEL_CSV = DATASET.parent / "docs" / "ac_inclusion_funnel.csv"


@pytest.mark.parametrize(
    ("instruction", "scenario"),
    [
        ("go to a place to take a short break for personal needs", "S1"),
        ("the washroom got on fire, help me find something to stop the fire", "S2"),
        ("the washroom got on fire, help me find something sto stop the fire", "S2"),
        ("It is too hot in here, take me somewhere I can get some fresh air", "S3old"),
        ("Take me somewhere I can sit and relax", "S3new"),
        ("go to lab_cb204", "S4"),
        ("Go to LAB CB204!", "S4"),
        ("go to cb203 entrance", "S4_cb203"),
        ("Take me to the closest plant", "S5"),
        ("go to cb204", None),
        ("go to node 7", None),
        ("go to toilet m", None),
        ("Take me to the farthest plant", None),
        ("", None),
        (None, None),
    ],
)
def test_shipped_patterns_classify_the_paper_instructions(
    instruction: str | None, scenario: str | None
) -> None:
    assert load_scenarios().classify(instruction) == scenario


def test_funnel_reproduces_the_published_csv_byte_for_byte() -> None:
    view = funnel_view(funnel(dataset_analysis()))
    assert view.csv_text is not None
    assert view.csv_text.encode() == FUNNEL_CSV.read_bytes()


def test_funnel_cli_csv_is_byte_identical() -> None:
    # Binary capture: text mode would translate the file's CRLF line endings.
    proc = subprocess.run(
        [sys.executable, "-m", "sasctl", "stats", "funnel", AC_LOGS, "--format", "csv"],
        capture_output=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == FUNNEL_CSV.read_bytes()


def test_funnel_counts() -> None:
    f = funnel(dataset_analysis())
    rows = {(r.row_type, r.label): (r.counts, r.total) for r in f.rows}
    assert f.sessions == ("session_a", "session_b", "session_c")
    assert rows[("logged_decisions", "all decision records in the 17 audit logs")] == (
        (85, 76, 4),
        165,
    )
    subtotal = next(r for r in f.rows if r.row_type == "scenario_subtotal")
    assert (subtotal.counts, subtotal.total) == ((37, 41, 4), 82)
    assert rows[("scenario_classified", "S2")] == ((4, 10, 1), 15)
    assert rows[("scenario_classified", "S5")] == ((12, 3, 0), 15)
    outside = next(r for r in f.rows if r.row_type == "outside_subtotal")
    assert (outside.counts, outside.total) == ((48, 35, 0), 83)


def test_expected_node_of_s5_is_the_nearest_plant_to_the_start_pose() -> None:
    d = dataset_analysis().decisions.collect()
    s5 = d.filter(d["scenario"] == "S5")
    # Start poses near node 5 (x≈2.2, y≈4.6) are nearest plant_5 (node 14); the corridor
    # start poses (y≈1.65) are nearest plant_3 (node 19).
    for row in s5.iter_rows(named=True):
        want = 14 if row["start_y"] > 4 else (20 if row["start_x"] > 7 else 19)
        assert row["expected_node"] == want


def _write(tmp_path: Path, doc: object) -> Path:
    p = tmp_path / "scenarios.json"
    p.write_bytes(orjson.dumps(doc))
    return p


def test_replacement_scenario_file_changes_the_classification(tmp_path: Path) -> None:
    doc = orjson.loads((ROOT / "sasctl" / "stats" / "scenarios.json").read_bytes())
    doc["scenarios"].append(
        {
            "id": "S6",
            "label": "farthest plant",
            "category": "Learning cycle",
            "pattern": "\\bfarthest plant\\b",
            "expected_node": 21,
            "expected_method": "L3b_vlm",
        }
    )
    s = load_scenarios(_write(tmp_path, doc))
    assert s.classify("Take me to the farthest plant") == "S6"
    assert s.source.endswith("scenarios.json")


@pytest.mark.parametrize(
    ("doc", "fragment"),
    [
        ([], "expected a JSON object"),
        ({"scenarios": []}, "scenarios: expected a non-empty list"),
        (
            {"scenarios": [{"id": "X", "pattern": "(", "expected_node": 1,
                            "expected_method": "m"}]},
            "scenarios[0].pattern: bad regular expression",
        ),
        (
            {"scenarios": [{"id": "X", "pattern": "x", "expected_method": "m"}]},
            "scenarios[0]: give exactly one of expected_node",
        ),
        (
            {"scenarios": [{"id": "X", "pattern": "x", "expected_node": "5",
                            "expected_method": "m"}]},
            "scenarios[0].expected_node: expected int",
        ),
        (
            {"scenarios": [{"id": 3, "pattern": "x", "expected_node": 5,
                            "expected_method": "m"}]},
            "scenarios[0].id: expected str",
        ),
        (
            {"scenarios": [{"id": "X", "pattern": "x", "expected_node": 5, "expected_method": "m"},
                           {"id": "X", "pattern": "y", "expected_node": 5,
                            "expected_method": "m"}]},
            "duplicate scenario ids ['X']",
        ),
    ],
)  # fmt: skip
def test_bad_scenario_file_names_the_field(tmp_path: Path, doc: object, fragment: str) -> None:
    path = _write(tmp_path, doc)
    with pytest.raises(UsageError) as err:
        load_scenarios(path)
    assert str(path) in str(err.value)
    assert fragment in str(err.value)


def test_scenario_file_that_is_not_json() -> None:
    with pytest.raises(UsageError, match=r"x\.json: not valid JSON"):
        parse_scenarios("x.json", b"{not json")


def test_missing_scenario_file(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="cannot read the scenario file"):
        load_scenarios(tmp_path / "absent.json")
