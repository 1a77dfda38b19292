"""`--vlm SPEC` → the navigator's two L3b seams (escalate, confirm) and the model name.

`none` gives no seams: escalations are logged as `escalated` and visual confirmations as
skipped. `ollama://HOST:PORT/MODEL` is checked before the run starts (server up, model pulled);
`replay:FILE` answers from recorded replies. Both sit behind a per-process concurrency limit
(`--vlm-concurrency`) whose waiting time is logged as `timing.vlm_queue_ms`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sasctl.digest.load import LoadedDigest
from sasctl.env import Environment
from sasctl.navigate.confirm import ConfirmFn, graph_neighbours, vlm_confirm
from sasctl.navigate.contract import build_manifest
from sasctl.navigate.l3b import L3bReasoner
from sasctl.navigate.navigator import EscalateFn
from sasctl.navigate.vlm.ollama import DEFAULT_TIMEOUT_S
from sasctl.navigate.vlm.spec import open_vlm


@dataclass(frozen=True, slots=True)
class VlmSeams:
    """What a `--vlm` spec plugs into the navigator, and what the startup record says of it."""

    escalate: EscalateFn | None
    confirm: ConfirmFn | None
    model: str | None
    provenance: dict[str, Any] = field(default_factory=dict)


def vlm_seams(
    spec: str,
    env: Environment,
    digest: LoadedDigest,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    concurrency: int = 1,
) -> VlmSeams:
    """Parse `--vlm`; an unknown spec is a usage error naming the accepted forms."""
    setup = open_vlm(spec.strip(), timeout_s=timeout_s, concurrency=concurrency)
    if setup is None:
        return VlmSeams(None, None, None)
    manifest = build_manifest(env)
    confirm = vlm_confirm(
        manifest, env.policy.pose_confirmation_radius_m, setup.backend, graph_neighbours(env)
    )
    return VlmSeams(L3bReasoner(setup.backend, digest), confirm, setup.model, setup.provenance)
