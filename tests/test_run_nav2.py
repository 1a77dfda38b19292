"""The Nav2 backend without ROS: goal construction, message filling, the import guard, and the
ComputeRoute → FollowPath / NavigateToPose fallback flow over stand-in action clients."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import pytest

from sasctl.env import default_env
from sasctl.navigate.backends.base import RobotError
from sasctl.navigate.backends.nav2 import (
    INSTALL_HINT,
    Nav2Robot,
    compute_route_goal,
    follow_path_goal,
    navigate_to_pose_goal,
    node_goal_yaw,
    pose_stamped,
    quaternion_z_w,
    spin_goal,
    to_message,
)

ENV = default_env()
SUCCEEDED, ABORTED = 4, 6


def test_compute_route_goal_by_node_ids() -> None:
    g = compute_route_goal(0, 5)
    assert (g.action, g.server) == ("ComputeRoute", "compute_route")
    assert g.fields == {"start_id": 0, "goal_id": 5, "use_start": False, "use_poses": False}
    with pytest.raises(ValueError, match="uint16"):
        compute_route_goal(0, 70_000)


def test_pose_goals_carry_map_frame_and_quaternion() -> None:
    z, w = quaternion_z_w(math.pi / 2)
    assert (z, w) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))
    # The route graph's node orientations are these quaternions: cb204 has z = w = 0.7.
    g = navigate_to_pose_goal(2.2, 4.8, math.pi / 2)
    assert (g.action, g.server) == ("NavigateToPose", "navigate_to_pose")
    pose = g.fields["pose"]
    assert pose["header"] == {"frame_id": "map"}
    assert pose["pose"]["position"] == {"x": 2.2, "y": 4.8, "z": 0.0}
    assert pose["pose"]["orientation"]["z"] == pytest.approx(z)
    assert pose_stamped(0, 0, 0)["pose"]["orientation"] == {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def test_spin_and_follow_path_goals() -> None:
    s = spin_goal(math.pi, 7.25)
    assert (s.action, s.server) == ("Spin", "spin")
    assert s.fields == {"target_yaw": math.pi, "time_allowance": {"sec": 7, "nanosec": 250_000_000}}
    path = object()
    f = follow_path_goal(path)
    assert f.fields["path"] is path and f.fields["controller_id"] == "FollowPath"


def test_fallback_heading_is_the_last_route_segment() -> None:
    path, _ = ENV.shortest_path(0, 5)  # ... junction_w1 (2.2, 3.0) -> cb204 (2.2, 4.8)
    assert node_goal_yaw(ENV, path) == pytest.approx(math.pi / 2)
    assert node_goal_yaw(ENV, [5]) == 0.0


class Msg:
    """A stand-in ROS message: attributes spring into existence, nested ones too."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        child = Msg()
        object.__setattr__(self, name, child)
        return child


def test_to_message_fills_nested_fields() -> None:
    goal = to_message(Msg(), navigate_to_pose_goal(1.0, 2.0, 0.0).fields)
    assert goal.pose.header.frame_id == "map"
    assert (goal.pose.pose.position.x, goal.pose.pose.position.y) == (1.0, 2.0)
    assert goal.pose.pose.orientation.w == 1.0
    assert goal.behavior_tree == ""


def test_without_rclpy_the_error_says_what_to_install() -> None:
    with pytest.raises(RobotError) as err:
        Nav2Robot.connect(ENV, None, {}, 1.0)
    assert str(err.value) == str(RobotError(INSTALL_HINT))  # options spelled as flags
    assert str(err.value).startswith("--backend nav2 needs ROS 2")
    assert "ros-jazzy-rclpy" in INSTALL_HINT and "source /opt/ros/jazzy/setup.bash" in INSTALL_HINT


# -- the control flow, over stand-in rclpy pieces ------------------------------------------


class Future:
    def __init__(self, value: Any) -> None:
        self.value = value

    def done(self) -> bool:
        return True

    def result(self) -> Any:
        return self.value


class FakeNav2:
    """Action servers that answer from a script and move the AMCL pose on success."""

    def __init__(self, status: dict[str, int]) -> None:
        self.status = status
        self.sent: list[tuple[str, Any]] = []
        self.pose_cb: Any = None
        self.cancelled = 0

    def amcl(self, x: float, y: float) -> None:
        p = SimpleNamespace(
            position=SimpleNamespace(x=x, y=y), orientation=SimpleNamespace(z=0.0, w=1.0)
        )
        self.pose_cb(SimpleNamespace(pose=SimpleNamespace(pose=p)))

    def ros(self) -> tuple[Any, ...]:
        fake = self

        class Rclpy:
            started = False

            @staticmethod
            def ok() -> bool:
                return Rclpy.started

            @staticmethod
            def init() -> None:
                Rclpy.started = True

            @staticmethod
            def shutdown() -> None:
                Rclpy.started = False

            @staticmethod
            def spin_once(node: Any, timeout_sec: float) -> None:
                pass

        class Node:
            def __init__(self, name: str) -> None:
                self.name = name

            def create_subscription(self, msg: Any, topic: str, cb: Any, qos: int) -> None:
                assert topic == "/amcl_pose"
                fake.pose_cb = cb
                fake.amcl(0.0, 0.0)

            def destroy_node(self) -> None:
                pass

        class ActionClient:
            def __init__(self, node: Any, action_type: Any, server: str) -> None:
                self.action = action_type.__name__
                self.server = server

            def wait_for_server(self, timeout_sec: float) -> bool:
                return self.action in fake.status

            def send_goal_async(self, goal: Any) -> Future:
                fake.sent.append((self.action, goal))
                code = fake.status[self.action]
                if code == SUCCEEDED and self.action in ("FollowPath", "NavigateToPose"):
                    target = goal.pose.pose.position if self.action == "NavigateToPose" else None
                    fake.amcl(*(target.x, target.y) if target else (2.2, 4.7))
                result = SimpleNamespace(status=code, result=SimpleNamespace(path="route-path"))
                handle = SimpleNamespace(
                    accepted=True,
                    get_result_async=lambda: Future(result),
                    cancel_goal_async=lambda: None,
                )
                return Future(handle)

        actions = SimpleNamespace(
            **{
                name: type(name, (), {"Goal": Msg})
                for name in ("ComputeRoute", "FollowPath", "NavigateToPose", "Spin")
            }
        )
        return Rclpy, ActionClient, Node, object, actions


def _robot(status: dict[str, int]) -> tuple[Nav2Robot, FakeNav2]:
    fake = FakeNav2(status)
    return Nav2Robot(ENV, fake.ros()), fake


ALL_OK = dict.fromkeys(("ComputeRoute", "FollowPath", "NavigateToPose", "Spin"), SUCCEEDED)


def test_route_then_follow_path() -> None:
    bot, fake = _robot(ALL_OK)
    res = bot.navigate(5)
    assert [a for a, _ in fake.sent] == ["ComputeRoute", "FollowPath"]
    route_goal, follow_goal = fake.sent[0][1], fake.sent[1][1]
    assert (route_goal.start_id, route_goal.goal_id, route_goal.use_poses) == (0, 5, False)
    assert follow_goal.path == "route-path"
    assert res.outcome == "mission_complete"
    assert res.end_pose.y == pytest.approx(4.7) and res.xy_error_m == pytest.approx(0.1)


def test_route_server_failure_falls_back_to_navigate_to_pose() -> None:
    bot, fake = _robot({**ALL_OK, "ComputeRoute": ABORTED})
    res = bot.navigate(5)
    assert [a for a, _ in fake.sent] == ["ComputeRoute", "NavigateToPose"]
    pose = fake.sent[1][1].pose
    assert pose.header.frame_id == "map"
    assert (pose.pose.position.x, pose.pose.position.y) == (2.2, 4.8)
    assert res.outcome == "mission_complete"
    bot2, _ = _robot({**ALL_OK, "ComputeRoute": ABORTED, "NavigateToPose": ABORTED})
    assert bot2.navigate(5).outcome == "fallback_missed"  # as the logged node-7 failures


def test_follow_path_failure_is_a_miss_and_spin_blocks_meanwhile() -> None:
    bot, _ = _robot({**ALL_OK, "FollowPath": ABORTED})
    res = bot.navigate(21)
    assert res.outcome == "missed" and res.distance_traveled_m == 0.0
    assert bot.spinning() is False
    assert bot.spin(math.pi) is True


def test_missing_action_server_is_one_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = FakeNav2({k: v for k, v in ALL_OK.items() if k != "Spin"})
    monkeypatch.setattr("sasctl.navigate.backends.nav2._import_ros", fake.ros)
    monkeypatch.setattr("sasctl.navigate.backends.nav2.SERVER_WAIT_S", 0.01)
    with pytest.raises(RobotError, match=r"action server 'spin' \(Spin\) did not appear"):
        Nav2Robot.connect(ENV, None, {}, 1.0)
