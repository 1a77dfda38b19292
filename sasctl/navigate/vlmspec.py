"""`--vlm SPEC` → the navigator's two L3b seams (escalate, confirm) and the model name.

`none` gives no seams: escalations are logged as `escalated` and visual confirmations as
skipped. Issue 7 (branch `vlm`) adds `ollama://HOST:PORT/MODEL` here.
"""

from __future__ import annotations

from dataclasses import dataclass

from sasctl.digest.load import LoadedDigest
from sasctl.env import Environment
from sasctl.errors import UsageError
from sasctl.navigate.confirm import ConfirmFn
from sasctl.navigate.navigator import EscalateFn

KNOWN = ("none",)


@dataclass(frozen=True, slots=True)
class VlmSeams:
    """What a `--vlm` spec plugs into the navigator."""

    escalate: EscalateFn | None
    confirm: ConfirmFn | None
    model: str | None


def vlm_seams(spec: str, env: Environment, digest: LoadedDigest) -> VlmSeams:
    """Parse `--vlm`; an unknown spec is a usage error naming the accepted forms."""
    if spec.strip().lower() == "none":
        return VlmSeams(None, None, None)
    raise UsageError(f"--vlm {spec}: unknown VLM; accepted: {', '.join(KNOWN)}")
