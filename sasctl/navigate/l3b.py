"""The navigator's L3b wiring: `--vlm SPEC` -> the escalate and confirm seams (§4.3).

Escalation builds the prompt, asks the model, and parses its reply into an L3bDecision. The
decision is a proposal: the executive contract's validator still checks that the node is in the
graph and within `max_goal_distance_m`. A reply with no usable JSON, or a transport failure,
comes back with `node_id` None and a `parse_status`, so the navigator logs an `escalated` record
(nav_outcome `vlm_failed`) and the robot does not move.

`none` gives no seams: escalations are logged as `escalated` and visual confirmations as
skipped. `ollama://HOST:PORT/MODEL` is checked before the run starts (server up, model pulled);
`replay:FILE` answers from recorded replies. Both sit behind a per-process concurrency limit
(`--vlm-concurrency`) whose waiting time is logged as `timing.vlm_queue_ms`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sasctl.contract import Manifest, Observation, build_manifest
from sasctl.digest.load import LoadedDigest
from sasctl.env import Environment, Pose
from sasctl.navigate.confirm import ConfirmFn, graph_neighbours, vlm_confirm
from sasctl.navigate.navigator import EscalateFn
from sasctl.vlm.ask import OPTIONS, ask
from sasctl.vlm.ollama import DEFAULT_TIMEOUT_S
from sasctl.vlm.parse import parse_decision
from sasctl.vlm.prompt import DECISION_SCHEMA, decision_prompt
from sasctl.vlm.settings import VlmSettings
from sasctl.vlm.spec import open_vlm
from sasctl.vlm.types import L3bDecision, VlmBackend


@dataclass(frozen=True)
class L3bReasoner:
    """The `escalate` seam: a backend, the digest (for the memory prefix), the model options."""

    backend: VlmBackend
    digest: LoadedDigest | None = None
    options: Mapping[str, Any] = field(default_factory=lambda: dict(OPTIONS))

    def prompt(self, instruction: str, manifest: Manifest, pose: Pose, image: bool) -> str:
        """The exact prompt this reasoner sends."""
        return decision_prompt(instruction, manifest, pose, self.digest, image=image)

    def __call__(self, instruction: str, obs: Observation, manifest: Manifest) -> L3bDecision:
        """Escalate one instruction; never raises for a bad reply or a failed call."""
        image = obs.image_jpeg
        prompt = self.prompt(instruction, manifest, obs.pose, image is not None)
        text, error, vlm_ms, queue_ms, details = ask(
            self.backend, prompt, image, self.options, DECISION_SCHEMA
        )
        model = details.get("model")
        if text is None:
            return L3bDecision(
                None, error or "", "vlm_error", None, vlm_ms, queue_ms, model, details
            )
        parsed = parse_decision(text)
        if parsed.repairs:
            details["parse_repairs"] = list(parsed.repairs)
        if parsed.extra_keys:
            details["ignored_keys"] = list(parsed.extra_keys)
        return L3bDecision(
            parsed.node_id, parsed.reason, parsed.parse_status, text, vlm_ms, queue_ms, model,
            details,
        )  # fmt: skip


@dataclass(frozen=True, slots=True)
class VlmSeams:
    """What a `--vlm` spec plugs into the navigator, and what the startup record says of it."""

    escalate: EscalateFn | None
    confirm: ConfirmFn | None
    model: str | None
    provenance: dict[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()


def vlm_seams(
    spec: str,
    env: Environment,
    digest: LoadedDigest,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    concurrency: int = 1,
    settings: VlmSettings | None = None,
) -> VlmSeams:
    """Parse `--vlm`; an unknown spec is a usage error naming the accepted forms."""
    setup = open_vlm(spec.strip(), timeout_s=timeout_s, concurrency=concurrency, settings=settings)
    if setup is None:
        return VlmSeams(None, None, None)
    manifest = build_manifest(env)
    options = dict(setup.settings.options)
    confirm = vlm_confirm(
        manifest,
        env.policy.pose_confirmation_radius_m,
        setup.backend,
        graph_neighbours(env),
        options,
    )
    return VlmSeams(
        L3bReasoner(setup.backend, digest, options),
        confirm,
        setup.model,
        setup.provenance,
        setup.warnings,
    )
