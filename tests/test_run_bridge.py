"""The HTTP bridge backend against a loopback context server started by each test."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest

from sasctl.audit.validate import validate_paths
from sasctl.contract import Manifest, Observation
from sasctl.env import Pose, default_env
from sasctl.errors import SasctlError, UsageError
from sasctl.navigate.backends import BackendOptions
from sasctl.navigate.backends.base import RobotError
from sasctl.navigate.backends.bridge import BridgeRobot, parse_paths, pose_from_json
from sasctl.navigate.session import RunOptions, run_session
from sasctl.vlm.types import L3bDecision
from tests.run_helpers import decisions, make_navigator, records

ENV = default_env()
JPEG = b"\xff\xd8\xff\xe0" + b"frame" * 10


class FakeRobot:
    """The state behind the loopback context server."""

    def __init__(self, paths: dict[str, str] | None = None) -> None:
        self.pose = {"x": 0.0, "y": 0.0, "yaw": 0.0}
        self.paths = {**parse_paths([]), **(paths or {})}
        self.slow: set[str] = set()
        self.missing: set[str] = set()
        self.requests: list[tuple[str, str]] = []
        self.graph = ENV.files.graph.read_bytes()
        self.goals: list[dict[str, Any]] = []


def _handler(robot: FakeRobot) -> type[BaseHTTPRequestHandler]:
    by_path = {v: k for k, v in robot.paths.items()}

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

        def _send(self, code: int, body: bytes, ctype: str = "application/json") -> None:
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def _route(self, method: str) -> None:
            name = by_path.get(self.path)
            robot.requests.append((method, self.path))
            if name is None or name in robot.missing:
                self._send(404, b'{"detail": "Not Found"}')
                return
            if name in robot.slow:
                time.sleep(1.5)
            if name == "pose":
                self._send(200, json.dumps({"pose": robot.pose}).encode())
            elif name == "graph":
                self._send(200, robot.graph)
            elif name == "objects":
                objs = [
                    {"obj_id": "lab_cb204", "class_name": "laboratory", "source": "manual",
                     "x": 2.2, "y": 4.8},
                    {"obj_id": "chair_11", "class_name": "chair", "source": "yolo",
                     "x": 0.6, "y": 3.4, "confidence": 0.6},
                ]  # fmt: skip
                self._send(200, json.dumps({"objects": objs}).encode())
            elif name == "camera":
                self._send(200, JPEG, "image/jpeg")
            elif name == "status":
                self._send(200, b'{"spin_active": false}')
            elif name == "navigate":
                n = int(self.headers.get("Content-Length", 0))
                goal = json.loads(self.rfile.read(n))
                robot.goals.append(goal)
                robot.pose = {"x": goal["x"] + 0.2, "y": goal["y"], "yaw": 1.0}
                reply = {
                    "outcome": "mission_complete",
                    "nav_total_s": 31.5,
                    "distance_traveled_m": 5.25,
                    "battery": {"front": {"voltage": 11.9}},
                }
                self._send(200, json.dumps(reply).encode())
            else:
                self._send(200, b"{}")

        def do_GET(self) -> None:
            self._route("GET")

        def do_POST(self) -> None:
            self._route("POST")

    return Handler


@pytest.fixture
def server() -> Iterator[tuple[str, FakeRobot, ThreadingHTTPServer]]:
    robot = FakeRobot()
    yield from _serve(robot)


def _serve(robot: FakeRobot) -> Iterator[tuple[str, FakeRobot, ThreadingHTTPServer]]:
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), _handler(robot))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}", robot, httpd
    finally:
        httpd.shutdown()
        httpd.server_close()


def test_pose_shapes() -> None:
    assert pose_from_json([1.0, 2.0, 0.5]) == Pose(1.0, 2.0, 0.5)
    assert pose_from_json({"x": 1, "y": 2, "theta": 0.25}) == Pose(1.0, 2.0, 0.25)
    assert pose_from_json({"pose": {"x": 1, "y": 2}}) == Pose(1.0, 2.0, 0.0)
    p = pose_from_json(
        {"position": {"x": 1, "y": 2}, "orientation": {"z": 0.7071068, "w": 0.7071068}}
    )
    assert p is not None and p.yaw == pytest.approx(1.5707963, abs=1e-6)
    assert pose_from_json({"x": "1", "y": 2}) is None
    assert pose_from_json("nope") is None


def test_bridge_paths_are_configurable() -> None:
    paths = parse_paths(["pose=/amcl_pose", "camera=/image.jpg"])
    assert paths["pose"] == "/amcl_pose" and paths["camera"] == "/image.jpg"
    assert paths["graph"] == "/graph"
    with pytest.raises(UsageError, match="NAME=/path"):
        parse_paths(["odometry=/odom"])


def test_context_reads(server: tuple[str, FakeRobot, ThreadingHTTPServer]) -> None:
    url, robot, _ = server
    bot = BridgeRobot.connect(ENV, url)
    assert bot.pose() == Pose(0.0, 0.0, 0.0)
    assert bot.camera_jpeg() == JPEG
    assert bot.spinning() is False
    (chair,) = bot.detections()  # static POIs come from the env, not the bridge
    assert chair.obj_id == "chair_11" and chair.source == "yolo"
    assert chair.nearest_node_id == 2  # hall_exit (0.5, 3.2)
    assert chair.attributes["confidence"] == 0.6
    res = bot.navigate(5)
    assert robot.goals == [{"node_id": 5, "x": 2.2, "y": 4.8}]
    assert res.outcome == "mission_complete" and res.nav_total_s == 31.5
    assert res.distance_traveled_m == 5.25
    assert res.xy_error_m == pytest.approx(0.2)
    assert res.extra == {"battery": {"front": {"voltage": 11.9}}}
    bot.close()


def test_run_over_the_bridge_logs_images_and_validates(
    server: tuple[str, FakeRobot, ThreadingHTTPServer], tmp_path: Path
) -> None:
    url, robot, _ = server
    opts = RunOptions(
        platform_id="xplorer-b",
        logs_dir=tmp_path / "logs",
        robot=BackendOptions(kind="bridge", bridge_url=url, timeout_s=2.0),
    )
    summary = run_session(opts, ["go to cb204", "go to toilet m", "somewhere nice"])
    assert summary.decisions == 3 and summary.backend == "bridge"
    log = summary.log_path
    assert validate_paths([log]).valid
    startup = records(log)[1]
    assert startup["backend"] == "bridge" and startup["context_server"] == url
    cb204, toilet, nice = decisions(log)
    assert cb204["images"]["start"].endswith("mission_1_cb204/start.jpg")
    assert (log.parent / cb204["images"]["finish"]).read_bytes() == JPEG
    assert cb204["timing"]["nav_total_s"] == 31.5
    assert cb204["extra"]["battery"] == {"front": {"voltage": 11.9}}
    assert toilet["confirmation"]["confirmation_method"] == "pose_based"
    assert nice["resolution_method"] == "escalated" and nice["images"] == {}
    assert [g["node_id"] for g in robot.goals] == [5, 0]


def test_live_detections_reach_the_l3b_manifest(
    server: tuple[str, FakeRobot, ThreadingHTTPServer], tmp_path: Path
) -> None:
    url, _, _ = server
    seen: list[Manifest] = []

    def escalate(instruction: str, obs: Observation, manifest: Manifest) -> L3bDecision:
        seen.append(manifest)
        assert obs.image_jpeg == JPEG
        assert obs.counts == {"static": 18, "dynamic": 1}
        return L3bDecision(None, "", "no_json", "", 1.0)

    bot = BridgeRobot.connect(ENV, url)
    nav = make_navigator(tmp_path, robot=bot, escalate=escalate)
    nav.start()
    nav.run_all(["Take me somewhere pretty"])
    assert [o.obj_id for o in seen[0].objects_at(2)] == ["hall_exit", "chair_11"]
    bot.close()


def test_custom_endpoint_paths(tmp_path: Path) -> None:
    robot = FakeRobot({"pose": "/amcl_pose", "camera": "/cam.jpg"})
    for url, _, _ in _serve(robot):
        with pytest.raises(RobotError, match=r"GET /pose answered HTTP 404 \(set the path"):
            BridgeRobot.connect(ENV, url)
        bot = BridgeRobot.connect(ENV, url, parse_paths(["pose=/amcl_pose", "camera=/cam.jpg"]))
        assert bot.camera_jpeg() == JPEG
        assert ("GET", "/cam.jpg") in robot.requests
        bot.close()


def test_robot_that_does_not_answer_in_time(
    server: tuple[str, FakeRobot, ThreadingHTTPServer],
) -> None:
    url, robot, _ = server
    robot.slow.add("pose")
    with pytest.raises(RobotError, match=r"GET /pose: no answer within 0.3 s"):
        BridgeRobot.connect(ENV, url, timeout_s=0.3)


def test_bridge_without_a_goal_endpoint(server: tuple[str, FakeRobot, ThreadingHTTPServer]) -> None:
    url, robot, _ = server
    robot.missing.add("navigate")
    bot = BridgeRobot.connect(ENV, url)
    with pytest.raises(RobotError, match=r"takes no goals .* use --backend nav2"):
        bot.navigate(5)
    robot.missing = {"camera", "status", "objects"}
    assert bot.camera_jpeg() is None and bot.spinning() is False and bot.detections() == ()
    bot.close()


def test_a_different_route_graph_is_refused(
    server: tuple[str, FakeRobot, ThreadingHTTPServer],
) -> None:
    url, robot, _ = server
    doc = json.loads(robot.graph)
    doc["features"] = [f for f in doc["features"] if f["properties"].get("id") != 23]
    robot.graph = json.dumps(doc).encode()
    with pytest.raises(RobotError, match=r"env-only nodes \[23\]"):
        BridgeRobot.connect(ENV, url)


def test_robot_lost_mid_run_ends_the_log_with_the_error(tmp_path: Path) -> None:
    robot = FakeRobot()
    gen = _serve(robot)
    url, _, httpd = next(gen)
    opts = RunOptions(
        platform_id="xplorer-b",
        logs_dir=tmp_path / "logs",
        robot=BackendOptions(kind="bridge", bridge_url=url, timeout_s=0.5),
    )

    def instructions() -> Iterator[str]:
        yield "go to cb204"
        httpd.shutdown()
        httpd.server_close()
        yield "go to toilet m"

    with pytest.raises(SasctlError, match="cannot connect"):
        run_session(opts, instructions())
    (log,) = sorted((tmp_path / "logs").glob("*.jsonl"))
    recs = records(log)
    assert [r["_type"] for r in recs] == [
        "session_start",
        "navigator_startup",
        "decision",
        "shutdown",
    ]
    assert recs[-1]["reason"].startswith(f"error: robot at {url}")
    assert validate_paths([log]).valid
    gen.close()
