"""The replay backend: answers from recorded replies, for tests and demos without a GPU."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sasctl.vlm.errors import VlmError
from sasctl.vlm.prompt import confirm_node_of, instruction_of
from sasctl.vlm.script import Script
from sasctl.vlm.types import VlmReply


def prompt_text(messages: list[dict[str, Any]]) -> str:
    """The text of the last user message: what the prompt builder produced.

    The content is a string (Ollama) or a list of parts (OpenAI: text and image_url parts).
    """
    for m in reversed(messages):
        if m.get("role") != "user":
            continue
        content = m.get("content")
        if isinstance(content, str):
            return content
        if isinstance(content, list):
            return "".join(
                str(p.get("text", ""))
                for p in content
                if isinstance(p, dict) and p.get("type") == "text"
            )
    return ""


def describe_prompt(prompt: str) -> str:
    """A short human name for a prompt, used in error messages."""
    node = confirm_node_of(prompt)
    if node is not None:
        return f"confirmation of node {node}"
    instruction = instruction_of(prompt)
    return f"instruction {instruction!r}" if instruction is not None else "this prompt"


class ReplayBackend:
    """A VlmBackend that answers from a Script; no network, no timing of its own."""

    def __init__(self, script: Script, name: str | None = None) -> None:
        self.script = script
        self.model = name or f"replay:{script.source}"
        self.calls = 0

    @classmethod
    def from_file(cls, path: Path) -> ReplayBackend:
        """Load a JSONL replay file (see `script.py` for the format)."""
        return cls(Script.load(path))

    def chat(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> VlmReply:
        """The next recorded reply for this prompt; a VlmError when there is none."""
        self.calls += 1
        prompt = prompt_text(messages)
        entry = self.script.answer(prompt)
        if entry is None:
            raise VlmError(f"{self.script.source}: no recorded reply for {describe_prompt(prompt)}")
        if entry.error is not None:
            raise VlmError(f"{self.script.source}: recorded error: {entry.error}")
        return VlmReply(text=entry.reply, model=self.model)
