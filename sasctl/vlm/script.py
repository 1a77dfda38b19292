"""Recorded replies keyed by prompt: the shared script of the replay backend and the fake server.

A script is JSONL, one entry per line. The key is one of
  {"prompt_sha256": "<hex>"}       the exact prompt,
  {"instruction": "<text>"}        a decision prompt for this instruction (§4.2-normalised),
  {"confirm_node": 9}              a confirmation prompt for this node,
  {"kind": "decision" | "confirm"} any prompt of that kind not matched above,
plus `"reply"` (a string, or an object that is sent as its JSON text). Several entries with the
same key form a sequence answered in file order, then from the start again. The fake server
also reads `delay_s` (service time), `status` + `error` (an HTTP error answer) and `hold_until`
(keep the request until that many requests have arrived: a deterministic "same moment").
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sasctl.errors import located
from sasctl.fileio import read_jsonl
from sasctl.text import normalize
from sasctl.vlm.errors import VlmError
from sasctl.vlm.prompt import confirm_node_of, instruction_of, prompt_sha256

Key = tuple[str, str | int | None]
KINDS = ("decision", "confirm")


@dataclass(frozen=True, slots=True)
class Entry:
    """One scripted answer."""

    reply: str
    delay_s: float = 0.0
    status: int = 200
    error: str | None = None
    hold_until: int = 0


def kind_of(prompt: str) -> str:
    """'confirm' for a confirmation prompt, 'decision' for an L3b prompt, else 'other'."""
    if confirm_node_of(prompt) is not None:
        return "confirm"
    return "decision" if instruction_of(prompt) is not None else "other"


def _key(item: dict[str, Any], where: str, path: object, line: int) -> Key:
    if isinstance(item.get("prompt_sha256"), str):
        return ("sha", item["prompt_sha256"].lower())
    if isinstance(item.get("instruction"), str):
        return ("instruction", normalize(item["instruction"]))
    node = item.get("confirm_node")
    if isinstance(node, int) and not isinstance(node, bool):
        return ("confirm", node)
    if item.get("kind") in KINDS:
        return (str(item["kind"]), None)
    raise VlmError(
        located(
            path,
            "needs one of prompt_sha256, instruction, confirm_node or kind (decision|confirm)",
            line,
            where,
        )
    )


def _entry(item: dict[str, Any], path: object, line: int) -> Entry:
    reply = item.get("reply", "")
    if isinstance(reply, dict | list):
        reply = json.dumps(reply, ensure_ascii=False)
    if not isinstance(reply, str):
        raise VlmError(located(path, "must be a string or a JSON object", line, "reply"))
    delay = item.get("delay_s", 0.0)
    status = item.get("status", 200)
    hold = item.get("hold_until", 0)
    error = item.get("error")
    if isinstance(delay, bool) or not isinstance(delay, int | float) or delay < 0:
        raise VlmError(located(path, "must be a non-negative number", line, "delay_s"))
    if isinstance(status, bool) or not isinstance(status, int) or not 100 <= status <= 599:
        raise VlmError(located(path, "must be an HTTP status code", line, "status"))
    if isinstance(hold, bool) or not isinstance(hold, int) or hold < 0:
        raise VlmError(located(path, "must be a non-negative integer", line, "hold_until"))
    if error is not None and not isinstance(error, str):
        raise VlmError(located(path, "must be a string", line, "error"))
    return Entry(reply, float(delay), status, error, hold)


class Script:
    """Answers prompts from recorded entries; sequences advance per key, thread-safely."""

    def __init__(self, entries: Iterable[tuple[Key, Entry]], source: str = "<script>") -> None:
        self.source = source
        self._seqs: dict[Key, list[Entry]] = {}
        for key, entry in entries:
            self._seqs.setdefault(key, []).append(entry)
        self._next: dict[Key, int] = {}
        self._lock = threading.Lock()

    @classmethod
    def from_items(cls, items: Iterable[dict[str, Any]], source: str = "<script>") -> Script:
        """A script from already-parsed entries (tests, demos)."""
        pairs = []
        for i, item in enumerate(items, 1):
            pairs.append((_key(item, "entry", source, i), _entry(item, source, i)))
        return cls(pairs, source)

    @classmethod
    def load(cls, path: Path) -> Script:
        """Read a JSONL script; a defect names file, line and field."""
        pairs = []
        for n, item in read_jsonl(path, VlmError, missing="replay file not found"):
            if not isinstance(item, dict):
                raise VlmError(located(path, "each line must be a JSON object", n))
            pairs.append((_key(item, "key", path, n), _entry(item, path, n)))
        if not pairs:
            raise VlmError(located(path, "replay file has no entries"))
        return cls(pairs, str(path))

    def keys_for(self, prompt: str) -> list[Key]:
        """The keys that could answer a prompt, most specific first."""
        keys: list[Key] = [("sha", prompt_sha256(prompt))]
        instruction = instruction_of(prompt)
        node = confirm_node_of(prompt)
        if node is not None:
            keys += [("confirm", node), ("confirm", None)]
        elif instruction is not None:
            keys += [("instruction", normalize(instruction)), ("decision", None)]
        return keys

    def answer(self, prompt: str) -> Entry | None:
        """The next scripted entry for this prompt, or None when nothing matches."""
        with self._lock:
            for key in self.keys_for(prompt):
                seq = self._seqs.get(key)
                if seq:
                    i = self._next.get(key, 0)
                    self._next[key] = i + 1
                    return seq[i % len(seq)]
        return None
