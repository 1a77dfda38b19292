"""The values that cross the L3b seam: a model reply, the backend protocol, a decision."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol


@dataclass(frozen=True, slots=True)
class VlmReply:
    """A model's reply text plus what the server said about producing it."""

    text: str
    model: str
    timing: dict[str, Any] = field(default_factory=dict)  # Ollama: total_duration, eval_count, ...
    queue_ms: float = 0.0


class VlmBackend(Protocol):
    """A vision-language model endpoint: Ollama or OpenAI-compatible HTTP, or a replay.

    `schema` is the JSON Schema the reply should follow; a backend may constrain decoding to it
    or ignore it (the reply is parsed distrustfully either way).
    """

    def chat(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> VlmReply: ...


@dataclass(frozen=True, slots=True)
class L3bDecision:
    """The outcome of an L3b call: a node (to be validated) or a failure with the raw reply."""

    node_id: int | None
    reason: str
    parse_status: str  # ok | no_json | bad_node_id | transport_error | ...
    raw_reply: str | None
    vlm_ms: float
    queue_ms: float = 0.0
    model: str | None = None
    details: dict[str, Any] = field(
        default_factory=dict
    )  # prompt_chars, image_chars, ollama timing
