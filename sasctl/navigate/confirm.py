"""Post-arrival confirmation routing (§4.4, Table 3) and the confirmations that need no VLM.

The target node's POIs decide the method: all `none` → pose within the policy radius; any
visual signature (landmark, contextual, architectural) → a VLM check (`vlm_confirm`: a prompt
listing what the camera should see, the reply parsed into at_target / confidence / scene /
identified objects); without a VLM it is logged as skipped, with the reason. A node hosting no
POI has nothing to confirm (the v4.8 logs write `confirmation: null` there). The result is the
logs' `confirmation` object and never changes the navigation outcome.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from sasctl.audit.loggable import clip_text
from sasctl.contract import Manifest, Observation
from sasctl.env import Environment, euclidean
from sasctl.navigate.types import Confirmation
from sasctl.vlm.ask import OPTIONS, ask
from sasctl.vlm.parse import parse_confirmation
from sasctl.vlm.prompt import confirmation_prompt, confirmation_schema
from sasctl.vlm.types import VlmBackend

AUDIT_SCHEMA_VERSION = "2.1"
# When a node hosts POIs of several visual types, the most specific cue is the one to check.
VISUAL_PRIORITY = ("landmark", "contextual", "architectural")

ConfirmFn = Callable[[int, Observation], Confirmation]


@dataclass(frozen=True, slots=True)
class Signature:
    """What arrival at a node can be confirmed by: a signature type and the objects expected."""

    signature_type: str
    objects_expected: tuple[str, ...]

    @property
    def visual(self) -> bool:
        """True when confirming needs the camera and a VLM."""
        return self.signature_type != "none"


def signature_at(manifest: Manifest, node_id: int) -> Signature | None:
    """The confirmation signature of a node, or None when no POI is attached to it."""
    # Signatures are surveyed properties of static POIs; a live detection carries none.
    objs = manifest.objects_at(node_id, static_only=True)
    if not objs:
        return None
    visual = [o for o in objs if o.visual_signature_type != "none"]
    if not visual:
        return Signature("none", ())
    types = {o.visual_signature_type for o in visual}
    kind = next((t for t in VISUAL_PRIORITY if t in types), sorted(types)[0])
    return Signature(kind, tuple(o.obj_id for o in visual))


def pose_confirmation(
    manifest: Manifest, node_id: int, obs: Observation, radius_m: float
) -> Confirmation:
    """`none` signature: confirmed when the pose is within `radius_m` of the node (no VLM)."""
    node = manifest.nodes[node_id]
    dist = euclidean(obs.pose.x, obs.pose.y, node.x, node.y)
    ok = dist <= radius_m
    return Confirmation(
        {
            "audit_schema_version": AUDIT_SCHEMA_VERSION,
            "confirmation_method": "pose_based",
            "signature_type": "none",
            "node_id": node_id,
            "node_name": node.name,
            "confirmed": ok,
            "confidence": "HIGH" if ok else "LOW",
            "distance_m": round(dist, 2),
            "radius_m": radius_m,
            "objects_expected": [],
            "scene_context": f"pose-based confirmation at ({obs.pose.x:.2f}, {obs.pose.y:.2f})",
            "timestamp": obs.timestamp,
        }
    )


def skipped_confirmation(
    manifest: Manifest, node_id: int, sig: Signature, obs: Observation, reason: str
) -> Confirmation:
    """A visual signature that could not be checked: logged, never counted as confirmed."""
    return Confirmation(
        {
            "audit_schema_version": AUDIT_SCHEMA_VERSION,
            "confirmation_method": "skipped",
            "signature_type": sig.signature_type,
            "node_id": node_id,
            "node_name": manifest.nodes[node_id].name,
            "confirmed": None,
            "confidence": None,
            "objects_expected": list(sig.objects_expected),
            "scene_context": None,
            "parse_status": "skipped",
            "reason": reason,
            "timestamp": obs.timestamp,
        }
    )


NO_VLM_REASON = "no VLM configured (--vlm none): {kind} confirmation needs the camera and a VLM"


def default_confirm(manifest: Manifest, radius_m: float) -> ConfirmFn:
    """The confirmation used without a VLM: pose-based for `none`, skipped for visual types."""

    def confirm(node_id: int, obs: Observation) -> Confirmation:
        sig = signature_at(manifest, node_id) or Signature("none", ())
        if not sig.visual:
            return pose_confirmation(manifest, node_id, obs, radius_m)
        why = NO_VLM_REASON.format(kind=sig.signature_type)
        return skipped_confirmation(manifest, node_id, sig, obs, why)

    return confirm


def graph_neighbours(env: Environment) -> dict[int, tuple[int, ...]]:
    """Neighbours of every node over either edge direction (for context and layout prompts)."""
    out: dict[int, set[int]] = {n: set() for n in env.nodes}
    for e in env.edges:
        out[e.start].add(e.end)
        out[e.end].add(e.start)
    return {n: tuple(sorted(s)) for n, s in out.items()}


def vlm_confirmation(
    manifest: Manifest,
    node_id: int,
    sig: Signature,
    obs: Observation,
    backend: VlmBackend,
    neighbours: tuple[int, ...] = (),
    options: Mapping[str, Any] = OPTIONS,
) -> Confirmation:
    """A visual signature checked by the VLM; a bad reply or a failed call is logged as such."""
    prompt = confirmation_prompt(
        manifest,
        node_id,
        sig.signature_type,
        sig.objects_expected,
        neighbours,
        image=obs.image_jpeg is not None,
    )
    schema = confirmation_schema(sig.signature_type)
    text, error, vlm_ms, _, details = ask(backend, prompt, obs.image_jpeg, options, schema)
    rec: dict[str, Any] = {
        "audit_schema_version": AUDIT_SCHEMA_VERSION,
        "confirmation_method": f"vlm_{sig.signature_type}",
        "signature_type": sig.signature_type,
        "node_id": node_id,
        "node_name": manifest.nodes[node_id].name,
        "objects_expected": list(sig.objects_expected),
    }
    if text is None:
        rec |= {"confirmed": None, "confidence": None, "parse_status": "vlm_error",
                "reasoning": error}  # fmt: skip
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
            rec |= clip_text("raw_reply", text)
    rec |= {"vlm_ms": round(vlm_ms, 2), "image": obs.image_jpeg is not None}
    if details.get("model"):
        rec["model"] = details["model"]
    rec["timestamp"] = obs.timestamp
    return Confirmation(rec)


def vlm_confirm(
    manifest: Manifest,
    radius_m: float,
    backend: VlmBackend,
    neighbours: Mapping[int, tuple[int, ...]] | None = None,
    options: Mapping[str, Any] = OPTIONS,
) -> ConfirmFn:
    """The confirm seam with a VLM: pose-based for `none`, the VLM for visual signatures."""
    near = dict(neighbours or {})

    def confirm(node_id: int, obs: Observation) -> Confirmation:
        sig = signature_at(manifest, node_id) or Signature("none", ())
        if not sig.visual:
            return pose_confirmation(manifest, node_id, obs, radius_m)
        return vlm_confirmation(
            manifest, node_id, sig, obs, backend, near.get(node_id, ()), options
        )

    return confirm
