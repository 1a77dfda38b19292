"""`sasctl vlm prompt` and `sasctl vlm check`: show exactly what the model would be sent."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sasctl.contract import build_manifest
from sasctl.digest.load import load_digest
from sasctl.env import Pose, load_env
from sasctl.errors import UsageError, opt
from sasctl.navigate.confirm import Signature, graph_neighbours, signature_at
from sasctl.vlm.prompt import confirmation_prompt, decision_prompt, prompt_sha256
from sasctl.vlm.spec import open_vlm

SECTION_HEADS = (
    ("memory prefix", "OBSERVED ENVIRONMENT (from cross-session memory):"),
    ("current state", "CURRENT STATE:"),
    ("navigation graph", "NAVIGATION GRAPH NODES (frame: map):"),
    ("semantic objects", "SEMANTIC OBJECTS BY ZONE:"),
    ("designated seating", "DESIGNATED SEATING/RESTING LOCATIONS"),
    ("task and rules", "TASK:"),
)


@dataclass(frozen=True, slots=True)
class ShownPrompt:
    """A prompt, its hash and which §4.3 sections it contains (line numbers, 1-based)."""

    kind: str  # decision | confirm
    text: str
    sha256: str
    sections: tuple[tuple[str, int], ...]
    warning: str | None = None


def sections_of(text: str) -> tuple[tuple[str, int], ...]:
    """The §4.3 sections present in a decision prompt, with the line each starts on."""
    lines = text.splitlines()
    found = []
    for name, head in SECTION_HEADS:
        at = next((i for i, ln in enumerate(lines, 1) if ln.startswith(head)), None)
        if at is not None:
            found.append((name, at))
    return tuple(found)


def show_prompt(
    instruction: str | None,
    *,
    env_dir: Path | None = None,
    digest: Path | None = None,
    pose: Pose | None = None,
    image: bool = True,
    confirm_node: int | None = None,
) -> ShownPrompt:
    """Build the decision prompt for an instruction, or the confirmation prompt for a node."""
    env = load_env(env_dir)
    manifest = build_manifest(env)
    if confirm_node is not None:
        if confirm_node not in env.nodes:
            raise UsageError(f"{opt('confirm')} {confirm_node}: no such node in the route graph")
        sig = signature_at(manifest, confirm_node) or Signature("none", ())
        if not sig.visual:
            raise UsageError(
                f"{opt('confirm')} {confirm_node}: node has no visual signature; arrival there is "
                "confirmed by pose (no VLM prompt)"
            )
        near = graph_neighbours(env).get(confirm_node, ())
        text = confirmation_prompt(
            manifest, confirm_node, sig.signature_type, sig.objects_expected, near, image=image
        )
        return ShownPrompt("confirm", text, prompt_sha256(text), ())
    if not instruction:
        raise UsageError(
            f"give an instruction (or {opt('confirm')} NODE for a confirmation prompt)"
        )
    loaded = load_digest(digest) if digest is not None else None
    text = decision_prompt(instruction, manifest, pose or Pose(0.0, 0.0), loaded, image=image)
    warning = loaded.warning if loaded is not None and not loaded.loaded else None
    return ShownPrompt("decision", text, prompt_sha256(text), sections_of(text), warning)


def check_vlm(spec: str, timeout_s: float) -> dict[str, Any]:
    """Ask a `--vlm` endpoint whether it is up and has the model; its startup provenance."""
    setup = open_vlm(spec, timeout_s=timeout_s)
    if setup is None:
        raise UsageError(f"{opt('vlm')} none: nothing to check")
    return {"spec": spec, **setup.provenance}
