"""L3b escalation (§4.3): build the prompt, ask the model, parse its reply into an L3bDecision.

The decision is a proposal: the executive contract's validator still checks that the node is
in the graph and within `max_goal_distance_m`. A reply with no usable JSON, or a transport
failure, comes back with `node_id` None and a `parse_status`, so the navigator logs an
`escalated` record (nav_outcome `vlm_failed`) and the robot does not move.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sasctl.digest.load import LoadedDigest
from sasctl.navigate.contract import Manifest, Observation
from sasctl.navigate.types import L3bDecision, Pose, VlmBackend
from sasctl.navigate.vlm.errors import VlmError
from sasctl.navigate.vlm.ollama import TIMING_FIELDS
from sasctl.navigate.vlm.parse import parse_decision
from sasctl.navigate.vlm.prompt import decision_prompt, prompt_sha256

# §4.3: low variance for consistent spatial reasoning; room for a short JSON reply.
OPTIONS: Mapping[str, Any] = {"temperature": 0.3, "num_predict": 500, "num_ctx": 16384}
# What the records keep of Ollama's reply metadata (flattened into `vlm_response`).
KEPT_TIMING = (
    *TIMING_FIELDS,
    "done_reason",
    "thinking_chars",
    "queue_local_ms",
    "queue_server_ms",
)


def tokens_per_sec(timing: Mapping[str, Any]) -> float | None:
    """eval_count / eval_duration, as the authors' records carry it."""
    n, ns = timing.get("eval_count"), timing.get("eval_duration")
    if isinstance(n, int) and isinstance(ns, int) and ns > 0:
        return round(n / (ns / 1e9), 1)
    return None


def ask(
    backend: VlmBackend, prompt: str, image: bytes | None, options: Mapping[str, Any]
) -> tuple[str | None, str | None, float, float, dict[str, Any]]:
    """One chat call: (reply text | None, error | None, vlm_ms, queue_ms, details)."""
    messages = [{"role": "user", "content": prompt}]
    images = [image] if image else []
    details: dict[str, Any] = {
        "prompt_chars": len(prompt),
        "image_chars": (len(image) + 2) // 3 * 4 if image else 0,  # base64 length
        "prompt_sha256": prompt_sha256(prompt),
        "options": dict(options),
        "think": False,
    }
    t0 = time.perf_counter()
    try:
        reply = backend.chat(messages, images, dict(options))
    except VlmError as err:
        elapsed = (time.perf_counter() - t0) * 1000
        details["model"] = getattr(backend, "model", None)
        return None, str(err), elapsed, 0.0, details
    elapsed = (time.perf_counter() - t0) * 1000
    details["model"] = reply.model
    details |= {k: reply.timing[k] for k in KEPT_TIMING if k in reply.timing}
    tps = tokens_per_sec(reply.timing)
    if tps is not None:
        details["tokens_per_sec"] = tps
    # Queueing is reported apart from inference, so vlm_ms stays the model's own time.
    return reply.text, None, max(0.0, elapsed - reply.queue_ms), reply.queue_ms, details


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
        text, error, vlm_ms, queue_ms, details = ask(self.backend, prompt, image, self.options)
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
