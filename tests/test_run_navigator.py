"""The navigator loop: records for every path (L3a, negation, escalation, L3b seam, blocked),
the confirm seam, cycle numbers, start-up and shutdown, fault-tolerant digests, Ctrl-C."""

from __future__ import annotations

import os
import signal
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sasctl.audit import read_logs
from sasctl.audit.validate import validate_paths
from sasctl.contract import Manifest, Observation
from sasctl.digest.load import load_digest
from sasctl.env import Pose, default_env, load_env
from sasctl.navigate.interrupts import Abandon, Interrupts
from sasctl.navigate.types import Confirmation
from sasctl.vlm.types import L3bDecision
from tests.conftest import FIXTURES
from tests.run_helpers import DIGEST_B, ScriptedRobot, decisions, make_navigator, records

ENV = default_env()
SCRIPT = [
    "go to cb204",
    "Take me to the closest plant",
    "go to a place to take a short break for personal needs",
    "go to node 7",
    "dont take me to the restroom",
    "Take me somewhere pretty",
    "go to node 99",
]


def test_scripted_sim_run_writes_a_valid_log_the_reader_reads(tmp_path: Path) -> None:
    nav = make_navigator(tmp_path)
    nav.start()
    assert nav.run_all(SCRIPT) == "end_of_input"
    log = nav.writer.path
    report = validate_paths([log])
    assert report.valid, [str(e) for f in report.files for e in f.errors]
    assert report.records == {
        "session_start": 1,
        "navigator_startup": 1,
        "decision": 7,
        "shutdown": 1,
    }
    assert report.files[0].warnings == []
    audit = read_logs([log])
    d = audit.decisions
    assert d["seq"].to_list() == [1, 2, 3, 4, 5, 6, 7]
    assert d["platform_id"].unique().to_list() == ["xplorer-c"]
    assert d["schema_version"].unique().to_list() == ["2.1"]
    assert d["memory_digest_hash"].unique().to_list() == ["97241265217eb4b08e26fb718eb21f40"]
    assert d["resolution_method"].to_list() == [
        "L3a_deterministic",
        "L3a_deterministic",
        "L3a_m3_preference",
        "L3a_deterministic",
        "L3b_vlm_negation_blocked",
        "escalated",
        "L3a_deterministic",
    ]
    assert d["node_id"].to_list() == [5, 14, 0, 7, 0 - 1, None, 99]
    assert d["nav_outcome"].to_list()[4:] == ["clarification_requested", "not_executed", "blocked"]
    assert d["resolution_step"].to_list() == [2, 6, 0, 1, None, None, 1]
    m3 = d.row(2, named=True)
    assert m3["m3_promotion_triggered"] is True
    assert m3["m3_jaccard"] == 1.0 and m3["m3_frequency"] == 17 and m3["m3_threshold"] == 0.6
    # Every moved decision starts where the previous one ended: one robot, one trajectory.
    moved = d.filter(d["allowed"].fill_null(False))
    for prev, cur in zip(
        moved.iter_rows(named=True), list(moved.iter_rows(named=True))[1:], strict=False
    ):
        assert (cur["start_x"], cur["start_y"]) == (prev["end_x"], prev["end_y"])
    assert d["timestamp"].is_sorted()
    st = audit.startups.row(0, named=True)
    assert st["memory_status"] == "loaded" and st["m3_preferences_count"] == 6
    assert st["geojson_md5"] == ENV.md5()["geojson_md5"]
    assert st["route_graph_md5"] == ENV.md5()["route_graph_md5"]
    assert st["version"].startswith("sasctl-")
    last = records(log)[-1]
    assert last["_type"] == "shutdown" and last["_seq"] == 8
    assert last["decisions"] == 7 and last["reason"] == "end_of_input"


def test_decision_records_carry_every_schema_field(tmp_path: Path) -> None:
    nav = make_navigator(tmp_path)
    nav.start()
    nav.run_all(["go to cb204"])
    rec = decisions(nav.writer.path)[0]
    assert set(rec) == {
        "_type", "_seq", "timestamp", "platform_id", "instruction", "resolution_method",
        "node_id", "node_name", "validation", "nav_outcome", "cycle_number", "timing",
        "reroute_count", "blocked_attempts", "confirmation", "vlm_response", "images", "extra",
    }  # fmt: skip
    assert set(rec["timing"]) >= {"resolve_ms", "vlm_ms", "nav_total_s", "validate_ms"}
    assert set(rec["extra"]) >= {
        "start_pose", "end_pose", "xy_error_m", "distance_traveled_m",
        "m3_promotion_triggered", "m3_match_info", "resolution_step", "escalation_reason",
        "negation_markers", "negation_forbidden_nodes",
    }  # fmt: skip
    assert rec["validation"]["checks_passed"] == [
        "action_in_allowlist: ComputeRoute",
        "node_exists: 5",
        "goal_distance_ok: 5.28m <= 50.0m",
    ]
    assert rec["confirmation"]["confirmation_method"] == "skipped"


def test_negation_and_escalation_never_move_the_robot(tmp_path: Path) -> None:
    robot = ScriptedRobot(ENV, start=Pose(2.2, 4.8, 0.0))
    nav = make_navigator(tmp_path, robot=robot)
    nav.start()
    nav.run_all(["never go to a place to take a short break for personal needs", "somewhere nice"])
    assert robot.goals == []
    assert robot.camera_calls == 0  # no image on a path that does not reach L3b
    neg, esc = decisions(nav.writer.path)
    assert neg["resolution_method"] == "L3b_vlm_negation_blocked"
    assert neg["node_id"] == -1 and neg["nav_outcome"] == "clarification_requested"
    assert neg["validation"] is None
    assert neg["extra"]["negation_markers"] and 0 in neg["extra"]["negation_forbidden_nodes"]
    assert esc["resolution_method"] == "escalated" and esc["node_id"] is None
    assert esc["nav_outcome"] == "not_executed"
    assert "no VLM configured (--vlm none)" in esc["extra"]["escalation_reason"]
    for r in (neg, esc):
        assert r["extra"]["start_pose"] == r["extra"]["end_pose"] == [2.2, 4.8, 0.0]
        assert r["extra"]["distance_traveled_m"] == 0.0


def test_blocked_goals_are_logged_with_the_failed_check(tmp_path: Path) -> None:
    tiny = load_env(FIXTURES / "env" / "tiny")
    robot = ScriptedRobot(tiny)
    nav = make_navigator(tmp_path, robot=robot, env=tiny, digest=load_digest(None))
    nav.start()
    nav.run_all(["go to far_lab", "go to node 42", "go to hall"])
    assert robot.goals == [1]  # only the reachable hall was driven to
    far, missing, hall = decisions(nav.writer.path)
    assert far["nav_outcome"] == "blocked" and far["node_id"] == 2
    assert far["validation"] == {
        "allowed": False,
        "reason": "BLOCK: goal_distance_ok: 80.00m > 50.0m",
        "checks_passed": ["action_in_allowlist: ComputeRoute", "node_exists: 2"],
        "checks_failed": ["goal_distance_ok: 80.00m > 50.0m"],
    }
    assert far["blocked_attempts"][0]["checks_failed"] == ["goal_distance_ok: 80.00m > 50.0m"]
    assert missing["node_id"] == 42 and missing["node_name"] is None
    assert missing["validation"]["checks_failed"] == ["node_exists: 42 is not in the route graph"]
    assert hall["nav_outcome"] == "mission_complete"
    assert validate_paths([nav.writer.path]).valid


def test_spin_in_progress_blocks_navigation(tmp_path: Path) -> None:
    robot = ScriptedRobot(ENV)
    robot.spin = True
    nav = make_navigator(tmp_path, robot=robot)
    nav.start()
    nav.run_all(["go to cb204"])
    (rec,) = decisions(nav.writer.path)
    assert robot.goals == []
    assert rec["validation"]["checks_failed"] == [
        "no_active_spin: ComputeRoute blocked while a Spin is active"
    ]


def test_escalate_seam_gets_image_and_manifest_and_is_validated(tmp_path: Path) -> None:
    seen: list[tuple[str, Observation, Manifest]] = []
    answers = iter(
        [
            L3bDecision(
                9, "radiator has seating", "ok", '{"node_id": 9}', 6733.0, 12.0, "qwen3.5:4b"
            ),
            L3bDecision(
                None, "no JSON", "no_json", "I think the radiator", 2100.0, model="qwen3.5:4b"
            ),
            L3bDecision(57, "hallucinated", "ok", '{"node_id": 57}', 3000.0, model="qwen3.5:4b"),
        ]
    )

    def escalate(instruction: str, obs: Observation, manifest: Manifest) -> L3bDecision:
        seen.append((instruction, obs, manifest))
        return next(answers)

    jpeg = b"\xff\xd8\xff\xe0frame"
    robot = ScriptedRobot(ENV, jpeg=jpeg)
    nav = make_navigator(tmp_path, robot=robot, digest=load_digest(None), escalate=escalate)
    nav.start()
    nav.run_all(["Take me somewhere I can sit and relax"] * 3)
    assert [s[0] for s in seen] == ["Take me somewhere I can sit and relax"] * 3
    assert all(s[1].image_jpeg == jpeg for s in seen)
    assert seen[0][2].allowed_actions == ENV.policy.allowed_actions
    assert robot.goals == [9]
    ok, garbage, hallucinated = decisions(nav.writer.path)
    assert ok["resolution_method"] == "L3b_vlm" and ok["node_id"] == 9
    assert ok["timing"]["vlm_ms"] == 6733.0 and ok["timing"]["vlm_queue_ms"] == 12.0
    assert ok["vlm_response"]["model"] == "qwen3.5:4b"
    assert ok["vlm_response"]["raw_reason"] == "radiator has seating"
    assert ok["images"]["start"].endswith("/start.jpg")
    saved = nav.writer.path.parent / ok["images"]["start"]
    assert saved.read_bytes() == jpeg
    assert garbage["resolution_method"] == "escalated" and garbage["node_id"] is None
    assert garbage["vlm_response"]["parse_status"] == "no_json"
    assert garbage["vlm_response"]["raw_reply"] == "I think the radiator"
    assert hallucinated["nav_outcome"] == "blocked" and hallucinated["node_id"] == 57
    assert hallucinated["resolution_method"] == "L3b_vlm"
    assert [r["cycle_number"] for r in (ok, garbage, hallucinated)] == [1, 2, 3]
    assert validate_paths([nav.writer.path]).valid


def test_confirm_seam_is_called_at_arrival_only_where_there_is_a_signature(
    tmp_path: Path,
) -> None:
    calls: list[tuple[int, Observation]] = []

    def confirm(node_id: int, obs: Observation) -> Confirmation:
        calls.append((node_id, obs))
        return Confirmation(
            {"confirmation_method": "vlm_landmark", "confirmed": True, "node_id": node_id}
        )

    jpeg = b"\xff\xd8arrival"
    robot = ScriptedRobot(ENV, jpeg=jpeg)
    nav = make_navigator(tmp_path, robot=robot, confirm=confirm)
    nav.start()
    nav.run_all(["go to cb204", "go to node 7", "go to toilet m"])
    assert [c[0] for c in calls] == [5, 0]  # node 7 (junction_w2) hosts no POI
    assert calls[0][1].image_jpeg == jpeg  # cb204: landmark, the camera frame is given
    assert calls[1][1].image_jpeg is None  # toilet_m: signature none, no image needed
    assert calls[0][1].pose == Pose(2.2, 4.8, 0.0)
    cb204, node7, toilet = decisions(nav.writer.path)
    assert cb204["confirmation"]["confirmation_method"] == "vlm_landmark"
    assert cb204["images"] == {
        "start": f"{nav.writer.session_id}/mission_1_cb204/start.jpg",
        "finish": f"{nav.writer.session_id}/mission_1_cb204/finish.jpg",
    }
    assert node7["confirmation"] is None
    assert toilet["confirmation"]["node_id"] == 0


def test_missed_run_is_not_confirmed(tmp_path: Path) -> None:
    robot = ScriptedRobot(ENV, outcome="missed")
    nav = make_navigator(tmp_path, robot=robot)
    nav.start()
    nav.run_all(["go to toilet m"])
    (rec,) = decisions(nav.writer.path)
    assert rec["nav_outcome"] == "missed" and rec["confirmation"] is None


@pytest.mark.parametrize(
    ("content", "status"),
    [(None, "missing"), (b"", "empty"), (b'{"l3a_promotions_ready": [', "corrupt")],
)
def test_missing_or_corrupt_digest_runs_without_memory(
    tmp_path: Path, content: bytes | None, status: str
) -> None:
    path = tmp_path / "memory_digest.json"
    if content is not None:
        path.write_bytes(content)
    nav = make_navigator(tmp_path / "logs", digest=load_digest(path))
    nav.start()
    nav.run_all(["go to a place to take a short break for personal needs", "go to cb204"])
    startup = records(nav.writer.path)[1]
    assert startup["memory_status"] == status
    assert startup["memory_loaded"] is False and startup["m3_preferences_count"] == 0
    assert "continuing without memory" in startup["memory_warning"]
    no_memory, cb204 = decisions(nav.writer.path)
    assert no_memory["resolution_method"] == "escalated"  # Step 0 is off without a digest
    assert cb204["nav_outcome"] == "mission_complete"
    assert validate_paths([nav.writer.path]).valid
    if content is not None:
        assert path.read_bytes() == content  # the digest is only read


def test_first_ctrl_c_finishes_the_decision_then_stops(tmp_path: Path) -> None:
    robot = ScriptedRobot(ENV, on_navigate=lambda _: os.kill(os.getpid(), signal.SIGINT))
    nav = make_navigator(tmp_path, robot=robot)
    with nav.interrupts.installed():
        nav.start()
        assert nav.run_all(["go to cb204", "go to toilet m", "go to node 7"]) == "interrupted"
    assert robot.goals == [5]
    recs = records(nav.writer.path)
    assert [r["_type"] for r in recs][-2:] == ["decision", "shutdown"]
    assert recs[-2]["nav_outcome"] == "mission_complete"
    assert recs[-1]["reason"] == "interrupted" and recs[-1]["decisions"] == 1


def test_abandoned_decision_is_logged_as_aborted(tmp_path: Path) -> None:
    def abandon(_: int) -> None:
        raise Abandon()

    robot = ScriptedRobot(ENV, start=Pose(1.0, 1.0, 0.0), on_navigate=abandon)
    nav = make_navigator(tmp_path, robot=robot)
    nav.start()
    assert nav.run_all(["go to cb204", "go to toilet m"]) == "interrupted"
    recs = records(nav.writer.path)
    aborted, shutdown = recs[-2], recs[-1]
    assert aborted["nav_outcome"] == "aborted"
    assert aborted["extra"]["end_pose"] == [1.0, 1.0, 0.0]
    assert shutdown["_type"] == "shutdown" and shutdown["decisions"] == 1
    assert validate_paths([nav.writer.path]).valid


def test_abandon_is_deferred_while_a_record_is_written() -> None:
    intr = Interrupts()
    intr.request_stop("interrupted")
    written = False
    with pytest.raises(Abandon), intr.critical():
        intr._on_sigint(signal.SIGINT, None)  # deferred, not raised mid-write
        written = True  # the record's write completes before the abandon is raised
    assert written


def test_same_instruction_in_a_row_counts_cycles(tmp_path: Path) -> None:
    nav = make_navigator(tmp_path, robot=ScriptedRobot(ENV))
    nav.start()
    nav.run_all(["go to cb204", "Go to CB204!", "go to toilet m", "go to cb204"])
    assert [r["cycle_number"] for r in decisions(nav.writer.path)] == [1, 2, 1, 1]


def test_digest_file_is_never_written(tmp_path: Path) -> None:
    before = DIGEST_B.read_bytes()
    nav = make_navigator(tmp_path)
    nav.start()
    nav.run_all(SCRIPT)
    assert DIGEST_B.read_bytes() == before


def test_sigterm_stops_after_the_decision(tmp_path: Path) -> None:
    robot = ScriptedRobot(ENV, on_navigate=lambda _: os.kill(os.getpid(), signal.SIGTERM))
    nav = make_navigator(tmp_path, robot=robot)
    with nav.interrupts.installed():
        nav.start()
        assert nav.run_all(["go to cb204", "go to toilet m"]) == "terminated"
    assert robot.goals == [5]
    assert records(nav.writer.path)[-1]["reason"] == "terminated"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.one_of(
            st.text(min_size=1, max_size=60),
            st.sampled_from(
                [*SCRIPT, "nu mă duce la toaletă", "go to node 3 or node 4", "nodul 14"]
            ),
        ),
        min_size=1,
        max_size=4,
    )
)
def test_any_instruction_gives_a_schema_valid_record(instructions: list[str]) -> None:
    from sasctl.audit.schema import violations

    with tempfile.TemporaryDirectory() as tmp:
        robot = ScriptedRobot(ENV)
        nav = make_navigator(Path(tmp), robot=robot)
        nav.writer.durable = False  # the property is about content, not durability
        nav.start()
        nav.run_all(instructions)
        recs = records(nav.writer.path)
        for rec in recs:
            assert violations(rec) == [], rec
        got = [r for r in recs if r["_type"] == "decision"]
        assert [d["instruction"] for d in got] == instructions
        for d in got:
            moved = d["extra"]["start_pose"] != d["extra"]["end_pose"]
            if moved:
                assert d["validation"]["allowed"] is True
                assert d["node_id"] in ENV.nodes
