"""The Nav2 backend: rclpy action clients ComputeRoute → FollowPath, NavigateToPose, Spin.

As on the SAIM Xplorers (§4.6), goals travel over ROS 2 DDS: ComputeRoute (Nav2 Route Server)
from the node nearest the robot to the goal node, then FollowPath on the returned path; when
the route server fails, a NavigateToPose fallback to the node's pose (an outcome of
`fallback_missed` when that fails too, as the logs record). The pose comes from `/amcl_pose`;
camera frames, when wanted, from the robot's HTTP context server (`--bridge-url`).

ROS 2 is not on PyPI: rclpy and nav2_msgs come with a ROS 2 Jazzy installation. The goal
builders below are plain data (`GoalSpec`) so they are tested without ROS; `to_message` fills
a ROS message from a spec, and is tested with stand-in message classes.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sasctl.audit.record import Outcome
from sasctl.env import Environment, Pose, euclidean
from sasctl.errors import EnvError
from sasctl.navigate.backends.base import RobotError
from sasctl.navigate.types import NavResult

INSTALL_HINT = (
    "--backend nav2 needs ROS 2 Jazzy's Python packages (rclpy, nav2_msgs, geometry_msgs), "
    "which pip cannot install: `sudo apt install ros-jazzy-rclpy ros-jazzy-nav2-msgs` and "
    "`source /opt/ros/jazzy/setup.bash` before running sasctl"
)
ACTIONS = {
    "ComputeRoute": ("compute_route", "nav2_msgs.action.ComputeRoute"),
    "FollowPath": ("follow_path", "nav2_msgs.action.FollowPath"),
    "NavigateToPose": ("navigate_to_pose", "nav2_msgs.action.NavigateToPose"),
    "Spin": ("spin", "nav2_msgs.action.Spin"),
}
MAP_FRAME = "map"
SERVER_WAIT_S = 10.0
GOAL_TIMEOUT_S = 600.0


@dataclass(frozen=True, slots=True)
class GoalSpec:
    """A Nav2 action goal as data: which action server, which type, which field values."""

    action: str  # ComputeRoute | FollowPath | NavigateToPose | Spin
    server: str  # the action server name
    fields: dict[str, Any] = field(default_factory=dict)


def quaternion_z_w(yaw: float) -> tuple[float, float]:
    """The (z, w) of a planar rotation by `yaw` radians."""
    return math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def _duration(seconds: float) -> dict[str, int]:
    sec = int(seconds)
    return {"sec": sec, "nanosec": round((seconds - sec) * 1e9)}


def pose_stamped(x: float, y: float, yaw: float, frame: str = MAP_FRAME) -> dict[str, Any]:
    """A geometry_msgs/PoseStamped as nested fields."""
    z, w = quaternion_z_w(yaw)
    return {
        "header": {"frame_id": frame},
        "pose": {
            "position": {"x": x, "y": y, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": z, "w": w},
        },
    }


def compute_route_goal(start_id: int, goal_id: int) -> GoalSpec:
    """Route Server goal by node ids (`use_poses` false: start_id/goal_id are used)."""
    for name, nid in (("start_id", start_id), ("goal_id", goal_id)):
        if not 0 <= nid <= 0xFFFF:
            raise ValueError(f"{name} {nid} does not fit ComputeRoute's uint16 node id")
    return GoalSpec(
        "ComputeRoute",
        ACTIONS["ComputeRoute"][0],
        {"start_id": start_id, "goal_id": goal_id, "use_start": False, "use_poses": False},
    )


def follow_path_goal(path: Any, controller_id: str = "FollowPath") -> GoalSpec:
    """Controller Server goal on the path ComputeRoute returned."""
    return GoalSpec(
        "FollowPath",
        ACTIONS["FollowPath"][0],
        {"path": path, "controller_id": controller_id, "goal_checker_id": ""},
    )


def navigate_to_pose_goal(x: float, y: float, yaw: float) -> GoalSpec:
    """BT Navigator goal to a map pose (the fallback when routing fails)."""
    return GoalSpec(
        "NavigateToPose",
        ACTIONS["NavigateToPose"][0],
        {"pose": pose_stamped(x, y, yaw), "behavior_tree": ""},
    )


def spin_goal(target_yaw: float, time_allowance_s: float = 10.0) -> GoalSpec:
    """Behavior Server Spin by `target_yaw` radians (relative)."""
    return GoalSpec(
        "Spin",
        ACTIONS["Spin"][0],
        {"target_yaw": target_yaw, "time_allowance": _duration(time_allowance_s)},
    )


def node_goal_yaw(env: Environment, path: list[int]) -> float:
    """The heading of the last route segment: the pose a NavigateToPose fallback asks for."""
    if len(path) < 2:
        return 0.0
    a, b = env.nodes[path[-2]], env.nodes[path[-1]]
    return math.atan2(b.y - a.y, b.x - a.x)


def to_message(target: Any, values: Mapping[str, Any]) -> Any:
    """Set nested fields on a ROS message (or any attribute object) from a spec's fields."""
    for name, value in values.items():
        if isinstance(value, Mapping):
            to_message(getattr(target, name), value)
        else:
            setattr(target, name, value)
    return target


def _import_ros() -> Any:
    try:
        import rclpy
        from rclpy.action import ActionClient
        from rclpy.node import Node
    except ImportError:
        raise RobotError(INSTALL_HINT) from None
    try:
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from nav2_msgs import action as nav2_action
    except ImportError:
        raise RobotError(INSTALL_HINT) from None
    return rclpy, ActionClient, Node, PoseWithCovarianceStamped, nav2_action


class Nav2Robot:
    """A robot commanded through Nav2 action servers over DDS."""

    def __init__(self, env: Environment, ros: Any, camera: Any = None) -> None:
        self.env = env
        rclpy, action_client, node_cls, pose_msg, self._nav2 = ros
        self._rclpy = rclpy
        if not rclpy.ok():
            rclpy.init()
        self._node = node_cls("sasctl_navigator")
        self._clients = {
            name: action_client(self._node, getattr(self._nav2, name), server)
            for name, (server, _) in ACTIONS.items()
        }
        self._pose: Pose | None = None
        self._lock = threading.Lock()
        self._spinning = False
        self._active: Any = None
        self._camera = camera
        self._node.create_subscription(pose_msg, "/amcl_pose", self._on_pose, 10)

    @classmethod
    def connect(
        cls,
        env: Environment,
        bridge_url: str | None,
        paths: Mapping[str, str],
        timeout_s: float,
    ) -> Nav2Robot:
        """Import rclpy (or say what to install), start a node, wait for servers and a pose."""
        ros = _import_ros()
        camera = None
        if bridge_url:
            from sasctl.navigate.backends.bridge import BridgeRobot

            camera = BridgeRobot(env, bridge_url, paths, timeout_s)
        bot = cls(env, ros, camera)
        for name, client in bot._clients.items():
            if not client.wait_for_server(timeout_sec=SERVER_WAIT_S):
                bot.close()
                raise RobotError(
                    f"Nav2 action server '{ACTIONS[name][0]}' ({name}) did not appear within "
                    f"{SERVER_WAIT_S:g} s: is Nav2 (with the Route Server) running on this "
                    "ROS_DOMAIN_ID?"
                )
        deadline = time.monotonic() + timeout_s
        while bot._pose is None and time.monotonic() < deadline:
            bot._spin_once()
        if bot._pose is None:
            bot.close()
            raise RobotError(f"no pose on /amcl_pose within {timeout_s:g} s: is AMCL localised?")
        return bot

    def _spin_once(self) -> None:
        # Process pending callbacks (the pose subscription) without blocking long.
        self._rclpy.spin_once(self._node, timeout_sec=0.05)

    def _on_pose(self, msg: Any) -> None:
        p = msg.pose.pose
        yaw = 2.0 * math.atan2(p.orientation.z, p.orientation.w)
        with self._lock:
            self._pose = Pose(p.position.x, p.position.y, math.atan2(math.sin(yaw), math.cos(yaw)))

    def pose(self) -> Pose:
        """The latest AMCL pose."""
        self._spin_once()
        with self._lock:
            if self._pose is None:
                raise RobotError("no pose received on /amcl_pose")
            return self._pose

    def camera_jpeg(self) -> bytes | None:
        """A frame from the context server when `--bridge-url` is given."""
        return self._camera.camera_jpeg() if self._camera is not None else None

    def spinning(self) -> bool:
        """True while a Spin goal sent by this navigator runs."""
        return self._spinning

    def _send(self, spec: GoalSpec) -> tuple[bool, Any]:
        goal = to_message(getattr(self._nav2, spec.action).Goal(), spec.fields)
        future = self._clients[spec.action].send_goal_async(goal)
        handle = self._wait(future)
        if handle is None or not handle.accepted:
            return False, None
        self._active = handle
        try:
            result = self._wait(handle.get_result_async())
        finally:
            self._active = None
        if result is None:
            return False, None
        succeeded = result.status == 4  # action_msgs/GoalStatus.STATUS_SUCCEEDED
        return succeeded, result.result

    def _wait(self, future: Any) -> Any:
        deadline = time.monotonic() + GOAL_TIMEOUT_S
        while not future.done() and time.monotonic() < deadline:
            self._rclpy.spin_once(self._node, timeout_sec=0.1)
        return future.result() if future.done() else None

    def spin(self, target_yaw: float) -> bool:
        """Rotate in place; navigation goals are blocked by the contract meanwhile."""
        self._spinning = True
        try:
            ok, _ = self._send(spin_goal(target_yaw))
            return ok
        finally:
            self._spinning = False

    def navigate(self, node_id: int) -> NavResult:
        """ComputeRoute → FollowPath; NavigateToPose when the route server fails."""
        start = self.pose()
        t0 = time.monotonic()
        node = self.env.nodes[node_id]
        entry = self.env.nearest_node(start.x, start.y)
        outcome = Outcome.MISSED
        routed, result = self._send(compute_route_goal(entry, node_id))
        if routed:
            ok, _ = self._send(follow_path_goal(result.path))
            outcome = Outcome.MISSION_COMPLETE if ok else Outcome.MISSED
        else:
            try:
                path, _ = self.env.shortest_path(entry, node_id)
            except EnvError:
                path = [node_id]
            ok, _ = self._send(navigate_to_pose_goal(node.x, node.y, node_goal_yaw(self.env, path)))
            outcome = Outcome.MISSION_COMPLETE if ok else Outcome.FALLBACK_MISSED
        end = self.pose()
        return NavResult(
            outcome=outcome,
            nav_total_s=round(time.monotonic() - t0, 2),
            start_pose=start,
            end_pose=end,
            xy_error_m=euclidean(end.x, end.y, node.x, node.y),
            # Without an odometry subscription the straight line is the honest lower bound.
            distance_traveled_m=euclidean(start.x, start.y, end.x, end.y),
        )

    def cancel(self) -> None:
        """Cancel the goal in flight."""
        if self._active is not None:
            self._active.cancel_goal_async()

    def close(self) -> None:
        """Destroy the node and, if we started it, shut rclpy down."""
        if self._camera is not None:
            self._camera.close()
        self._node.destroy_node()
        if self._rclpy.ok():
            self._rclpy.shutdown()
