"""The HTTP bridge backend: a client of the robot's context server (§4.6).

The robot serves its context as JSON (FastAPI on port 8080 in the paper): the localised pose,
the route graph, the semantic objects (static and YOLO) and a camera JPEG. The bridge is
stateless; every call reads the current value. Endpoint paths are configurable
(`--bridge-path pose=/amcl_pose`), since deployments name them differently.

Navigation: the paper's bridge is read-only and goals travel over ROS 2 DDS (`--backend nav2`).
For robots whose bridge also accepts goals, `navigate` POSTs `{"node_id", "x", "y"}` to the
`navigate` path and waits for `{"outcome", "nav_total_s", "distance_traveled_m",
"reroute_count"}`; a bridge without that endpoint gets one clear error saying so.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Mapping
from typing import Any

import httpx

from sasctl.audit.record import Outcome
from sasctl.contract import STATIC_SOURCES
from sasctl.env import Environment, Poi, Pose, euclidean
from sasctl.errors import UsageError
from sasctl.navigate.backends.base import RobotError
from sasctl.navigate.types import NavResult

DEFAULT_PATHS: dict[str, str] = {
    "pose": "/pose",
    "graph": "/graph",
    "objects": "/semantic_objects",
    "camera": "/camera",
    "status": "/status",
    "navigate": "/navigate",
    "cancel": "/cancel",
}
NAV_TIMEOUT_S = 600.0  # one goal on the corridor takes under 80 s; a stuck one is given up


def parse_paths(items: list[str]) -> dict[str, str]:
    """`name=/path` items (from `--bridge-path`) over the defaults; unknown names are errors."""
    paths = dict(DEFAULT_PATHS)
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or name not in DEFAULT_PATHS or not path.startswith("/"):
            raise UsageError(
                f"--bridge-path {item!r}: expected NAME=/path with NAME one of "
                f"{', '.join(DEFAULT_PATHS)}"
            )
        paths[name] = path
    return paths


def _num(value: Any) -> float | None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    return float(value) if ok else None


def pose_from_json(doc: Any) -> Pose | None:
    """Accept `{x, y, yaw}`, `{"pose": {...}}`, `{position, orientation}` or `[x, y, yaw]`."""
    if isinstance(doc, list) and len(doc) >= 2:
        vals = [_num(v) for v in doc[:3]]
        if vals[0] is not None and vals[1] is not None:
            return Pose(vals[0], vals[1], (vals[2] if len(vals) > 2 else None) or 0.0)
        return None
    if not isinstance(doc, dict):
        return None
    if isinstance(doc.get("pose"), dict | list):
        return pose_from_json(doc["pose"])
    if isinstance(doc.get("position"), dict):
        pos, ori = doc["position"], doc.get("orientation") or {}
        x, y = _num(pos.get("x")), _num(pos.get("y"))
        qz, qw = _num(ori.get("z")) or 0.0, _num(ori.get("w"))
        if x is None or y is None:
            return None
        yaw = 2.0 * math.atan2(qz, qw if qw is not None else 1.0)
        return Pose(x, y, math.atan2(math.sin(yaw), math.cos(yaw)))
    x, y = _num(doc.get("x")), _num(doc.get("y"))
    if x is None or y is None:
        return None
    return Pose(x, y, _num(doc.get("yaw", doc.get("theta"))) or 0.0)


def detections_from_json(doc: Any, env: Environment) -> tuple[Poi, ...]:
    """The dynamic (non-surveyed) objects of a semantic-objects reply, as manifest objects."""
    items = doc.get("objects", doc.get("features", [])) if isinstance(doc, dict) else doc
    if not isinstance(items, list):
        return ()
    found: list[Poi] = []
    for raw in items:
        if not isinstance(raw, dict):
            continue
        item = raw.get("properties", raw) if raw.get("type") == "Feature" else raw
        coords = (raw.get("geometry") or {}).get("coordinates") if "geometry" in raw else None
        source = str(item.get("source", "yolo"))
        obj_id = item.get("obj_id")
        if source in STATIC_SOURCES or not isinstance(obj_id, str) or not obj_id:
            continue  # static POIs come from the environment files, not from the bridge
        x = _num(item.get("x")) if coords is None else _num(coords[0])
        y = _num(item.get("y")) if coords is None else _num(coords[1])
        if x is None or y is None:
            continue
        nn = item.get("nearest_node_id")
        node = nn if isinstance(nn, int) and nn in env.nodes else env.nearest_node(x, y)
        attrs = dict(item.get("attributes") or {})
        conf = _num(item.get("confidence"))
        if conf is not None:
            attrs["confidence"] = conf
        found.append(
            Poi(
                obj_id=obj_id,
                class_name=str(item.get("class_name", "")),
                nearest_node_id=node,
                visual_signature_type="none",
                category=str(item.get("category", "dynamic")),
                x=x,
                y=y,
                attributes=attrs,
                source=source,
            )
        )
    return tuple(found)


class BridgeRobot:
    """A robot reached over its HTTP context server."""

    def __init__(
        self,
        env: Environment,
        base_url: str,
        paths: Mapping[str, str] | None = None,
        timeout_s: float = 5.0,
        transport: httpx.BaseTransport | None = None,
    ) -> None:
        self.env = env
        self.base_url = base_url.rstrip("/")
        self.paths = {**DEFAULT_PATHS, **(paths or {})}
        self.timeout_s = timeout_s
        self._http = httpx.Client(
            base_url=self.base_url, timeout=timeout_s, transport=transport, trust_env=False
        )
        self._last_pose: Pose | None = None

    @classmethod
    def connect(
        cls,
        env: Environment,
        base_url: str,
        paths: Mapping[str, str] | None = None,
        timeout_s: float = 5.0,
    ) -> BridgeRobot:
        """Create a client and check the robot answers with a pose."""
        if not base_url.startswith(("http://", "https://")):
            raise RobotError(f"--bridge-url {base_url!r}: expected http://HOST:PORT")
        bot = cls(env, base_url, paths, timeout_s)
        bot.pose()
        ids = bot.graph_node_ids()
        if ids is not None and ids != set(env.nodes):
            bot.close()
            only_robot = sorted(ids - set(env.nodes))[:5]
            only_env = sorted(set(env.nodes) - ids)[:5]
            raise RobotError(
                f"robot at {bot.base_url}: its route graph differs from the environment's "
                f"(robot-only nodes {only_robot}, env-only nodes {only_env}); "
                "node ids would name different places: pass --env with the robot's map"
            )
        return bot

    # -- HTTP ----------------------------------------------------------------------------

    def _request(
        self, method: str, name: str, *, json: Any = None, timeout: float | None = None
    ) -> httpx.Response:
        path = self.paths[name]
        where = f"robot at {self.base_url}: {method} {path}"
        try:
            return self._http.request(
                method, path, json=json, timeout=timeout if timeout is not None else self.timeout_s
            )
        except httpx.TimeoutException:
            raise RobotError(
                f"{where}: no answer within {timeout or self.timeout_s:g} s "
                "(is the context server up? check --bridge-url)"
            ) from None
        except httpx.HTTPError as exc:
            raise RobotError(
                f"{where}: cannot connect ({exc.__class__.__name__}: {exc}); "
                "is the context server running? check --bridge-url"
            ) from None

    def _json(self, method: str, name: str, **kw: Any) -> Any:
        resp = self._request(method, name, **kw)
        if resp.status_code != 200:
            raise RobotError(
                f"robot at {self.base_url}: {method} {self.paths[name]} answered HTTP "
                f"{resp.status_code} (set the path with --bridge-path {name}=/...)"
            )
        try:
            return resp.json()
        except ValueError:
            raise RobotError(
                f"robot at {self.base_url}: {method} {self.paths[name]} did not answer JSON"
            ) from None

    # -- RobotBackend --------------------------------------------------------------------

    def pose(self) -> Pose:
        """GET the localised pose."""
        doc = self._json("GET", "pose")
        pose = pose_from_json(doc)
        if pose is None:
            raise RobotError(
                f"robot at {self.base_url}: GET {self.paths['pose']} gave no x/y pose: "
                f"{str(doc)[:120]}"
            )
        self._last_pose = pose
        return pose

    def camera_jpeg(self) -> bytes | None:
        """GET the camera frame; None when the robot has no camera endpoint."""
        resp = self._request("GET", "camera")
        if resp.status_code != 200 or not resp.content.startswith(b"\xff\xd8"):
            return None
        return resp.content

    def spinning(self) -> bool:
        """Whether a Spin behaviour is running, when the bridge reports it (else False)."""
        resp = self._request("GET", "status")
        if resp.status_code != 200:
            return False
        try:
            doc = resp.json()
        except ValueError:
            return False
        return isinstance(doc, dict) and doc.get("spin_active") is True

    def detections(self) -> tuple[Poi, ...]:
        """Dynamic objects the robot currently reports (merged into the manifest)."""
        resp = self._request("GET", "objects")
        if resp.status_code != 200:
            return ()
        try:
            return detections_from_json(resp.json(), self.env)
        except ValueError:
            return ()

    def graph_node_ids(self) -> set[int] | None:
        """The node ids of the robot's route graph (to check it matches the environment)."""
        resp = self._request("GET", "graph")
        if resp.status_code != 200:
            return None
        try:
            doc = resp.json()
        except ValueError:
            return None
        feats = doc.get("features") if isinstance(doc, dict) else None
        if not isinstance(feats, list):
            return None
        return {
            f["properties"]["id"]
            for f in feats
            if isinstance(f, dict)
            and (f.get("geometry") or {}).get("type") == "Point"
            and isinstance((f.get("properties") or {}).get("id"), int)
        }

    def navigate(self, node_id: int) -> NavResult:
        """POST a goal and wait for the bridge to report its outcome."""
        start = self.pose()
        node = self.env.nodes[node_id]
        t0 = time.monotonic()
        resp = self._request(
            "POST",
            "navigate",
            json={"node_id": node_id, "x": node.x, "y": node.y},
            timeout=NAV_TIMEOUT_S,
        )
        if resp.status_code in (404, 405):
            raise RobotError(
                f"robot at {self.base_url}: the context server takes no goals "
                f"(POST {self.paths['navigate']} answered {resp.status_code}); use --backend nav2 "
                "to send Nav2 goals over DDS, or --bridge-path navigate=/..."
            )
        if resp.status_code != 200:
            raise RobotError(
                f"robot at {self.base_url}: POST {self.paths['navigate']} answered HTTP "
                f"{resp.status_code}"
            )
        try:
            doc = resp.json()
        except ValueError:
            doc = {}
        doc = doc if isinstance(doc, dict) else {}
        end = self.pose()
        outcome = doc.get("outcome")
        nav_s = _num(doc.get("nav_total_s"))
        dist = _num(doc.get("distance_traveled_m"))
        reroutes = doc.get("reroute_count")
        return NavResult(
            outcome=outcome if isinstance(outcome, str) and outcome else Outcome.MISSED,
            nav_total_s=round(nav_s if nav_s is not None else time.monotonic() - t0, 2),
            start_pose=start,
            end_pose=end,
            xy_error_m=euclidean(end.x, end.y, node.x, node.y),
            distance_traveled_m=dist
            if dist is not None
            else euclidean(start.x, start.y, end.x, end.y),
            reroute_count=reroutes if isinstance(reroutes, int) and reroutes >= 0 else 0,
            extra={k: doc[k] for k in ("yolo", "battery") if isinstance(doc.get(k), dict)},
        )

    def cancel(self) -> None:
        """Ask the robot to drop its goal (best effort: the robot may be gone)."""
        with contextlib.suppress(httpx.HTTPError):
            self._http.post(self.paths["cancel"], timeout=self.timeout_s)

    def close(self) -> None:
        """Close the HTTP connection pool."""
        self._http.close()
