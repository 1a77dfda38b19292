"""Step 1's pattern: "node N" (English) and "nodul N" (Romanian) in a normalised instruction."""

from __future__ import annotations

import re

NODE_REF = re.compile(r"\b(?:node|nodul)\s+(\d+)\b")


def node_refs(norm: str) -> list[int]:
    """The N of every "node N" / "nodul N" in a normalised instruction, in order."""
    if "nod" not in norm:
        return []
    return [int(m) for m in NODE_REF.findall(norm)]
