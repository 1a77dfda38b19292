"""The executive contract: validator strings as the real logs write them, manifest, observation,
confirmation routing."""

from __future__ import annotations

import dataclasses

import orjson
import pytest

from sasctl.audit import read_logs
from sasctl.contract import build_manifest, observe, validate_action
from sasctl.env import Policy, Pose, default_env, load_env
from sasctl.navigate.confirm import (
    default_confirm,
    pose_confirmation,
    signature_at,
)
from tests.conftest import DATASET, FIXTURES

ENV = default_env()
ORIGIN = Pose(0.0, 0.0, 0.0)


def test_validator_reproduces_every_logged_validation_object() -> None:
    frame = read_logs([DATASET]).decisions
    assert len(frame) == 165
    reproduced = 0
    from_origin = []
    for r in frame.iter_rows(named=True):
        pose = Pose(r["start_x"], r["start_y"], r["start_yaw"])
        v = validate_action(ENV.nodes, ENV.policy, r["node_id"], pose)
        assert v.allowed is r["allowed"] is True
        assert v.reason == r["validation_reason"] == "ALLOW: all checks passed"
        assert list(v.checks_failed) == r["checks_failed"] == []
        if list(v.checks_passed) == r["checks_passed"]:
            reproduced += 1
        else:
            from_origin.append(r)
    # The first decision of two sessions was validated before AMCL published a pose: the
    # navigator's pose was still the map origin, which gives exactly the logged distance.
    assert reproduced == 163
    assert [(r["file"].rsplit("/", 1)[-1], r["seq"]) for r in from_origin] == [
        ("audit_20260422_125210.jsonl", 1),
        ("audit_20260423_143541.jsonl", 1),
    ]
    for r in from_origin:
        v = validate_action(ENV.nodes, ENV.policy, r["node_id"], ORIGIN)
        assert list(v.checks_passed) == r["checks_passed"]
        assert r["checks_passed"][2] == "goal_distance_ok: 0.50m <= 50.0m"


def test_missing_node_is_blocked_without_a_distance_check() -> None:
    v = validate_action(ENV.nodes, ENV.policy, 99, ORIGIN)
    assert not v.allowed
    assert v.checks_passed == ("action_in_allowlist: ComputeRoute",)
    assert v.checks_failed == ("node_exists: 99 is not in the route graph",)
    assert v.reason == "BLOCK: node_exists: 99 is not in the route graph"
    assert v.goal_distance_m is None
    assert v.record() == {
        "allowed": False,
        "reason": "BLOCK: node_exists: 99 is not in the route graph",
        "checks_passed": ["action_in_allowlist: ComputeRoute"],
        "checks_failed": ["node_exists: 99 is not in the route graph"],
    }


def test_goal_beyond_max_distance_is_blocked() -> None:
    tiny = load_env(FIXTURES / "env" / "tiny")  # far_lab is 80 m from the dock
    v = validate_action(tiny.nodes, tiny.policy, 2, ORIGIN)
    assert not v.allowed
    assert v.checks_passed == ("action_in_allowlist: ComputeRoute", "node_exists: 2")
    assert v.checks_failed == ("goal_distance_ok: 80.00m > 50.0m",)
    assert v.failed_check == "goal_distance_ok: 80.00m > 50.0m"
    small = dataclasses.replace(ENV.policy, max_goal_distance_m=2.0)
    v = validate_action(ENV.nodes, small, 21, ORIGIN)  # plant_1 at (7.5, -0.9)
    assert v.checks_failed == ("goal_distance_ok: 7.55m > 2.0m",)
    assert validate_action(ENV.nodes, small, 0, ORIGIN).allowed  # toilet_m, 0.50 m


def test_action_outside_the_allowlist_and_spin_guard() -> None:
    v = validate_action(ENV.nodes, ENV.policy, 5, ORIGIN, action="PublishCmdVel")
    assert not v.allowed
    assert v.checks_failed[0].startswith("action_in_allowlist: PublishCmdVel is not in [")
    v = validate_action(ENV.nodes, ENV.policy, 5, ORIGIN, spin_active=True)
    assert not v.allowed
    assert v.checks_failed == ("no_active_spin: ComputeRoute blocked while a Spin is active",)
    # A Spin itself is not navigation, and a policy may switch the guard off.
    assert validate_action(
        ENV.nodes, ENV.policy, 5, ORIGIN, action="Spin", spin_active=True
    ).allowed
    lax = dataclasses.replace(ENV.policy, block_navigation_during_spin=False)
    assert validate_action(ENV.nodes, lax, 5, ORIGIN, spin_active=True).allowed


def test_checks_switched_off_by_policy_are_not_recorded() -> None:
    lax = Policy(require_action_in_allowlist=False, require_node_exists=False)
    v = validate_action(ENV.nodes, lax, 5, ORIGIN, action="Anything")
    assert v.allowed
    assert v.checks_passed == ("goal_distance_ok: 5.28m <= 50.0m",)


def test_manifest_and_observation() -> None:
    m = build_manifest(ENV)
    assert set(m.nodes) == set(range(24))
    assert len(m.objects) == 18
    assert m.allowed_actions == ("ComputeRoute", "FollowPath", "NavigateToPose", "Spin", "Stop")
    assert [o.obj_id for o in m.objects_at(8)] == ["lab_cb202", "fire_hydrant_cb202"]
    assert m.node(99) is None
    pose = Pose(2.2, 4.8, 0.0)  # at cb204
    obs = observe(m, pose, timestamp=12.5)
    assert obs.image_jpeg is None
    assert obs.counts == {"static": 18, "dynamic": 0}
    lab = next(i for i in obs.inventory if i.obj_id == "lab_cb204")
    assert lab.nearest_node_id == 5
    assert lab.distance_m == pytest.approx(0.0, abs=1e-9)
    jpeg = b"\xff\xd8fake"
    assert observe(m, pose, jpeg).image_jpeg == jpeg


def test_signature_routing_follows_table_3() -> None:
    m = build_manifest(ENV)
    assert signature_at(m, 0) is not None and signature_at(m, 0).signature_type == "none"  # type: ignore[union-attr]
    sig8 = signature_at(m, 8)
    assert sig8 is not None and sig8.visual
    assert sig8.objects_expected == ("lab_cb202", "fire_hydrant_cb202")
    sig20 = signature_at(m, 20)
    assert sig20 is not None and sig20.signature_type == "contextual"
    assert signature_at(m, 7) is None  # junction_w2 hosts no POI: nothing to confirm


def _first_real(method: str) -> dict[str, object]:
    for path in sorted((DATASET / "session_b" / "audits").glob("*.jsonl")):
        for line in path.read_bytes().splitlines():
            rec = orjson.loads(line)
            conf = rec.get("confirmation") or {}
            if conf.get("confirmation_method") == method:
                return dict(conf)
    raise AssertionError(method)


def test_pose_confirmation_has_the_real_record_shape() -> None:
    m = build_manifest(ENV)
    real = _first_real("pose_based")
    obs = observe(m, Pose(0.5049, 0.2722, -1.546), timestamp=1.0)
    conf = pose_confirmation(m, 0, obs, 1.5).record
    assert set(conf) == set(real)
    assert conf["confirmed"] is True and conf["confidence"] == "HIGH"
    assert conf["distance_m"] == real["distance_m"] == 0.27
    assert (
        conf["scene_context"] == real["scene_context"] == "pose-based confirmation at (0.50, 0.27)"
    )
    far = pose_confirmation(m, 0, observe(m, Pose(3.0, 0.0)), 1.5).record
    assert far["confirmed"] is False and far["confidence"] == "LOW"
    assert far["distance_m"] == 2.5


def test_default_confirmation_skips_visual_signatures_with_a_reason() -> None:
    m = build_manifest(ENV)
    confirm = default_confirm(m, 1.5)
    rec = confirm(5, observe(m, Pose(2.2, 4.5))).record
    assert rec["confirmation_method"] == "skipped"
    assert rec["confirmed"] is None
    assert rec["signature_type"] == "landmark"
    assert rec["objects_expected"] == ["lab_cb204"]
    assert "--vlm none" in str(rec["reason"])
    assert confirm(4, observe(m, Pose(0.5, 6.3))).record["confirmation_method"] == "pose_based"
