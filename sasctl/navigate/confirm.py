"""Visual confirmation after arrival (§4.4, Table 3), routed by the target's signature type.

`none` (or a junction without POIs): the pose must lie within the policy radius of the node;
no VLM call. `landmark`, `contextual`, `architectural`: a confirmation prompt listing what the
camera should see, the reply parsed into at_target / confidence / scene / identified objects.
The result is the logs' `confirmation` object; it never changes the navigation outcome.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from sasctl.env.model import euclidean
from sasctl.navigate.l3b import OPTIONS, ask
from sasctl.navigate.types import Confirmation, Pose, VlmBackend
from sasctl.navigate.vlm.parse import parse_confirmation
from sasctl.navigate.vlm.prompt import Affordances, confirmation_prompt, expected_objects

SCHEMA_VERSION = "2.1"


@dataclass(frozen=True)
class VisualConfirmer:
    """Confirms arrival at a node; a VLM backend is needed only for visual signatures."""

    aff: Affordances
    radius_m: float
    backend: VlmBackend | None = None
    neighbours: Mapping[int, tuple[int, ...]] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=lambda: dict(OPTIONS))
    clock: Callable[[], float] = time.time

    def _base(self, node_id: int, method: str, sig: str, expected: list[str]) -> dict[str, Any]:
        node = self.aff.node(node_id)
        return {
            "audit_schema_version": SCHEMA_VERSION,
            "confirmation_method": method,
            "signature_type": sig,
            "node_id": node_id,
            "node_name": node.name if node else None,
            "objects_expected": expected,
        }

    def pose_based(self, node_id: int, pose: Pose) -> Confirmation:
        """`none` signature: within `radius_m` of the node is confirmed (no camera, no VLM)."""
        rec = self._base(node_id, "pose_based", "none", [])
        node = self.aff.node(node_id)
        if node is None:
            rec |= {"confirmed": None, "confidence": None, "reasoning": "node not in the graph"}
        else:
            d = euclidean(pose.x, pose.y, node.x, node.y)
            ok = d <= self.radius_m
            rec |= {
                "confirmed": ok,
                "confidence": "HIGH" if ok else "LOW",
                "distance_m": round(d, 2),
                "radius_m": self.radius_m,
                "scene_context": f"pose-based confirmation at ({pose.x:.2f}, {pose.y:.2f})",
            }
        rec["timestamp"] = self.clock()
        return Confirmation(rec)

    def __call__(self, node_id: int, pose: Pose, image: bytes | None) -> Confirmation:
        """Confirm arrival at `node_id` from the pose (and camera frame) at arrival."""
        expected, sig = expected_objects(self.aff, node_id)
        if sig == "none":
            return self.pose_based(node_id, pose)
        names = [o.obj_id for o in expected]
        rec = self._base(node_id, f"vlm_{sig}", sig, names)
        if self.backend is None:
            rec |= {
                "confirmed": None,
                "confidence": None,
                "parse_status": "skipped",
                "reasoning": f"skipped: {sig} signature needs a VLM and none is configured "
                "(--vlm none)",
                "timestamp": self.clock(),
            }
            return Confirmation(rec)
        prompt, _, _ = confirmation_prompt(self.aff, node_id, self.neighbours.get(node_id, ()))
        text, error, vlm_ms, _, details = ask(self.backend, prompt, image, self.options)
        if text is None:
            rec |= {
                "confirmed": None,
                "confidence": None,
                "parse_status": "vlm_error",
                "reasoning": error,
            }
        else:
            p = parse_confirmation(text)
            rec |= {
                "confirmed": p.at_target,
                "confidence": p.confidence,
                "scene_description": p.scene_description,
                "scene_context": p.scene_context,
                "reasoning": p.reasoning,
                "payload": {"identified_objects": list(p.identified_objects)},
                "parse_status": p.parse_status,
            }
            if p.parse_status != "ok":
                rec["raw_reply"] = text
        rec |= {"vlm_ms": round(vlm_ms, 2), "image": image is not None}
        if details.get("model"):
            rec["model"] = details["model"]
        rec["timestamp"] = self.clock()
        return Confirmation(rec)
