"""Step 1's pattern: "node N" (English) and "nodul N" (Romanian), sign included.

Normalisation turns punctuation into spaces, so on normalised text "go to node -5" reads
"go to node 5": the minus sign that makes it a node no route graph has would be lost. The
references are therefore read from the folded text, where the separator between the word and
the number is still visible; one that ends in a minus (or a Unicode minus or dash) is negative.
Elsewhere the pattern matches exactly where `\\b(?:node|nodul)\\s+(\\d+)\\b` matches the normalised
text (punctuation and "_" are what normalisation turns into spaces).
"""

from __future__ import annotations

import re

from sasctl.env.model import MAX_NODE_ID
from sasctl.text import fold_nocache

NODE_REF = re.compile(r"(?<![^\W_])(?:node|nodul)([\W_]+)(\d+)(?![^\W_])")
_MINUS = ("-", "\u2212", "\u2013", "\u2014")


def node_refs(text: str) -> list[int]:
    """The N of every "node N" / "nodul N" in an instruction, in order, with its sign."""
    folded = fold_nocache(text)  # one pass over a short text; a cache would only churn
    if "nod" not in folded:
        return []
    out = []
    for m in NODE_REF.finditer(folded):
        sign = -1 if m.group(1).rstrip().endswith(_MINUS) else 1
        digits = m.group(2)
        # Beyond 18 digits the exact value cannot matter (no node has it) and int() of a
        # 10,000-digit string is refused by Python: any such number stands for itself as 10^18.
        out.append(sign * (int(digits) if len(digits) <= 18 else 10**18))
    return out


def node_refs_of(text: str, norm: str, words: tuple[str, ...]) -> tuple[int, ...]:
    """`node_refs(text)` given the text's normalised form and words, without a regex pass.

    The normalised words are the text's letter-and-digit runs, so on ASCII text with no
    minus sign "node N" is a word "node" or "nodul" followed by a word of digits; any other
    text (a sign to read, a Unicode digit) goes through `node_refs`.
    """
    if "nod" not in norm:  # normalising keeps every letter run, so "node" would be there
        return ()
    if not text.isascii() or "-" in text:
        return tuple(node_refs(text))
    return tuple(
        int(d) if len(d := words[i + 1]) <= 18 else 10**18
        for i, w in enumerate(words[:-1])
        if (w == "node" or w == "nodul") and words[i + 1].isdigit()
    )


def is_node_id(n: int) -> bool:
    """True when `n` could be a node id of some route graph (0..2^31-1)."""
    return 0 <= n <= MAX_NODE_ID
