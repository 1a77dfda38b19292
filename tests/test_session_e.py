"""Session E: the 115 real schema-2.1 logs validate, and every command runs on them (golden)."""

from __future__ import annotations

from pathlib import Path

import orjson
import pytest

from sasctl.audit import read_logs
from sasctl.audit.validate import validate_paths
from tests.conftest import GOLDEN, SESSION_E
from tests.golden.gen_session_e import DIGESTS, ENV_V2, outputs
from tests.stats_helpers import cli


@pytest.fixture(scope="module")
def rendered() -> dict[str, bytes]:
    return outputs()


def test_all_115_logs_validate_with_no_error() -> None:
    report = validate_paths([SESSION_E])
    assert report.valid and len(report.files) == 115
    assert report.records == {"session_start": 115, "navigator_startup": 115, "decision": 121}
    assert not [w for f in report.files for w in f.warnings]


def test_the_robots_fields_are_read_not_nulled() -> None:
    d = read_logs([SESSION_E]).decisions
    assert d.height == 121 and d["schema_version"].unique().to_list() == ["2.1"]
    # ten records log start_pose null: the pose columns are null there, and only there
    assert d["start_x"].null_count() == 10
    assert d["node_id"].null_count() == 0 and d["image_start"].null_count() == 0


@pytest.mark.parametrize(
    "name",
    [
        "validate.json",
        "replay.json",
        "funnel.csv",
        "memory/M1_environment.jsonl",
        "memory/M3_operator_preferences.jsonl",
        "memory/M5_task_history.jsonl",
        "memory/memory_digest.json",
    ],
)
def test_output_matches_golden(rendered: dict[str, bytes], name: str) -> None:
    assert rendered[name] == (GOLDEN / "session_e" / name).read_bytes(), (
        f"{name} differs: run `make golden` and review the diff"
    )


def test_the_golden_set_is_complete(rendered: dict[str, bytes]) -> None:
    on_disk = sorted(
        p.relative_to(GOLDEN / "session_e").as_posix()
        for p in (GOLDEN / "session_e").rglob("*")
        if p.is_file()
    )
    assert sorted(rendered) == on_disk


def test_replay_agrees_on_every_reproducible_decision(rendered: dict[str, bytes]) -> None:
    r = orjson.loads(rendered["replay.json"])
    assert (r["total"], r["agree"], r["reproducible"]) == (121, 118, 118)
    # The rest ran on digest aba2b031, which the dataset does not publish: said, with why.
    assert {e["verdict"] for e in r["disagree"]} == {"not_reproducible"}
    assert all("aba2b031" in e["evidence"]["missing_input"] for e in r["disagree"])


def test_m1_comes_from_the_map_the_logs_were_recorded_with(rendered: dict[str, bytes]) -> None:
    m1 = rendered["memory/M1_environment.jsonl"].decode()
    assert "fire_extinguisher_cb202" in m1 and "fire_hydrant_cb202" not in m1


def test_extract_cli_notes_the_map(tmp_path: Path) -> None:
    out = f"{tmp_path}/m"
    bundled = cli("extract", str(SESSION_E), "--memory", out)
    assert bundled.returncode == 0
    assert "M1 from the bundled FIIR map" in bundled.stdout
    assert "ran with POI file md5 2e483750" in bundled.stderr and "--env DIR" in bundled.stderr
    recorded = cli("extract", str(SESSION_E), "--memory", out, "--env", str(ENV_V2))
    assert recorded.returncode == 0 and recorded.stderr == ""
    assert "semantic_objects_static_v2.geojson (POIs md5 2e483750)" in recorded.stdout


def test_digest_stats_and_replay_commands_run() -> None:
    assert cli("stats", "funnel", str(SESSION_E), "--format", "csv").returncode == 0
    assert cli("stats", "fastpath", str(SESSION_E), "--format", "json").returncode == 0
    rep = cli("replay", str(SESSION_E), "--digest-dir", str(DIGESTS), "--env", str(ENV_V2))
    assert rep.returncode == 0 and "118/118 reproducible decisions agree" in rep.stdout
