"""The executive contract ⟨A, O, V, L⟩ of §4.5: affordance manifest, observation, validator.

[A] `Manifest`: the admissible targets (route-graph nodes with names and coordinates), the
semantic objects (static POIs plus any dynamic detections a backend reports) and the actions the
policy allows. The reasoning layer may only choose among these.
[O] `Observation`: pose, object inventory with nearest nodes, and the camera JPEG only when the
caller asks for it (the L3b path and visual confirmation; §4.1 "no image on the L3a path").
[V] `validate_action`: allowlist, node exists, goal distance ≤ `max_goal_distance_m`, no
navigation while a Spin is active. Every check is recorded exactly as the v4.8 logs record it
(`action_in_allowlist: ComputeRoute`, `node_exists: 0`, `goal_distance_ok: 0.50m <= 50.0m`,
reason `ALLOW: all checks passed`), so sasctl's records read like the robots' own.
[L] is the audit writer (`sasctl.audit.writer`) fed by `sasctl.navigate.records`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from math import hypot
from typing import Any

from sasctl.env import Environment, Node, Poi, Policy, Pose, Site, euclidean

NAVIGATION_ACTION = "ComputeRoute"
# POI `source` values of surveyed objects; anything else (e.g. "yolo") is a live detection.
STATIC_SOURCES = frozenset({"manual", "static", "survey"})
# Actions that move the base along a route; a Spin in progress blocks them (policy.yaml).
NAVIGATION_ACTIONS = frozenset({"ComputeRoute", "FollowPath", "NavigateToPose"})


@dataclass(frozen=True, slots=True)
class Manifest:
    """[A] What the reasoning layer may choose from: nodes, objects, allowed actions."""

    nodes: Mapping[int, Node] = field(hash=False, compare=False)
    objects: tuple[Poi, ...]
    allowed_actions: tuple[str, ...]
    site: Site = field(default_factory=Site)  # how the prompts describe robot and site

    def node(self, node_id: int) -> Node | None:
        """The node with this id, or None when the graph has no such node."""
        return self.nodes.get(node_id)

    def objects_at(self, node_id: int, static_only: bool = False) -> tuple[Poi, ...]:
        """Objects whose nearest node is `node_id`; `static_only` drops live detections."""
        return tuple(
            o
            for o in self.objects
            if o.nearest_node_id == node_id and (not static_only or o.source in STATIC_SOURCES)
        )


def build_manifest(env: Environment, dynamic: Iterable[Poi] = ()) -> Manifest:
    """The manifest for one decision cycle: the env's graph and POIs, plus dynamic detections."""
    return Manifest(env.nodes, (*env.pois, *dynamic), env.policy.allowed_actions, env.site)


@dataclass(frozen=True, slots=True)
class InventoryItem:
    """One object as the robot sees it now: where it is on the graph and how far away."""

    obj_id: str
    class_name: str
    nearest_node_id: int
    source: str
    distance_m: float


@dataclass(frozen=True, slots=True)
class Observation:
    """[O] A consistent snapshot: pose, object inventory, and the camera JPEG when requested."""

    pose: Pose
    inventory: tuple[InventoryItem, ...]
    image_jpeg: bytes | None = field(default=None, repr=False)
    timestamp: float = 0.0

    @property
    def counts(self) -> dict[str, int]:
        """Static (surveyed) and dynamic (detected) object counts."""
        static = sum(1 for i in self.inventory if i.source in STATIC_SOURCES)
        return {"static": static, "dynamic": len(self.inventory) - static}


def observe(
    manifest: Manifest, pose: Pose, image_jpeg: bytes | None = None, timestamp: float = 0.0
) -> Observation:
    """Normalise pose + objects (+ image) into an Observation; distances from the pose."""
    x, y = pose.x, pose.y
    inventory = tuple(
        [
            InventoryItem(
                o.obj_id, o.class_name, o.nearest_node_id, o.source, hypot(o.x - x, o.y - y)
            )
            for o in manifest.objects
        ]
    )
    return Observation(pose, inventory, image_jpeg, timestamp)


@dataclass(frozen=True, slots=True)
class Validation:
    """[V] The validator's verdict, shaped as the logs' `validation` object."""

    allowed: bool
    reason: str
    checks_passed: tuple[str, ...]
    checks_failed: tuple[str, ...]
    goal_distance_m: float | None = None

    def record(self) -> dict[str, Any]:
        """The `validation` object of a decision record."""
        return {
            "allowed": self.allowed,
            "reason": self.reason,
            "checks_passed": list(self.checks_passed),
            "checks_failed": list(self.checks_failed),
        }

    @property
    def failed_check(self) -> str | None:
        """The first check that blocked the action (None when allowed)."""
        return self.checks_failed[0] if self.checks_failed else None


def validate_action(
    nodes: Mapping[int, Node],
    policy: Policy,
    node_id: int,
    pose: Pose,
    *,
    action: str = NAVIGATION_ACTION,
    spin_active: bool = False,
) -> Validation:
    """Check a proposed action against the policy in the paper's order; stop at a missing node."""
    passed: list[str] = []
    failed: list[str] = []
    if policy.require_action_in_allowlist:
        if action in policy.allowed_actions:
            passed.append(f"action_in_allowlist: {action}")
        else:
            failed.append(f"action_in_allowlist: {action} is not in {list(policy.allowed_actions)}")
    node = nodes.get(node_id)
    distance: float | None = None
    if node is None:
        # Checked whatever `require_node_exists` says: a node the graph lacks has no pose to
        # send the robot to, so the flag can only relax what is logged, never what is allowed.
        failed.append(f"node_exists: {node_id} is not in the route graph")
    else:
        if policy.require_node_exists:
            passed.append(f"node_exists: {node_id}")
        distance = euclidean(pose.x, pose.y, node.x, node.y)
        limit = policy.max_goal_distance_m
        if distance <= limit:
            passed.append(f"goal_distance_ok: {distance:.2f}m <= {limit}m")
        else:
            failed.append(f"goal_distance_ok: {distance:.2f}m > {limit}m")
    # The v4.8 logs list three checks; the spin guard only appears when it fires, so that
    # records of an idle robot have exactly the shape of the published ones.
    if policy.block_navigation_during_spin and spin_active and action in NAVIGATION_ACTIONS:
        failed.append(f"no_active_spin: {action} blocked while a Spin is active")
    if failed:
        return Validation(False, f"BLOCK: {failed[0]}", tuple(passed), tuple(failed), distance)
    return Validation(True, "ALLOW: all checks passed", tuple(passed), (), distance)
