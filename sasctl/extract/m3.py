"""M3 operator preferences (§5.2): instruction key -> dominant node, and the promotion decision.

The key is the resolver's own (sorted content tokens, `sasctl.text.instruction_key`),
so a key computed here is the key Step 0 matches online. Only resolutions count: `escalated`
attempts and negation-blocked clarifications name no node, and a resolution the executive
contract blocked (`validation.allowed` false, e.g. a hallucinated node id) is no evidence for a
mapping: counting it could promote a node the validator refuses.

Promotion needs frequency >= min_frequency, consistency >= min_consistency and at least
min_l3b `L3b_vlm` resolutions *to the dominant node*: a VLM answer that went elsewhere is no
evidence for the mapping being promoted. (The public logs' one L3b resolution of "It is too hot
in here..." went to node 15 while its dominant node is 14, and the issue's golden facts say
that instruction is not promoted from the public logs alone.)
"""

from __future__ import annotations

from typing import Any

import polars as pl

from sasctl.audit.record import Method
from sasctl.env import Promotion
from sasctl.extract.frame import ORDER, Frame, at_end, collect, distinct, rounded
from sasctl.text import instruction_key

# A semantic-step answer (schema 2.2) counts like any L3a one: evidence of where an instruction
# goes, never an L3b resolution (promotion still needs min_l3b VLM answers, §5.2).
RESOLVED = (
    Method.DETERMINISTIC.value,
    Method.M3_PREFERENCE.value,
    Method.SEMANTIC.value,
    Method.L3B_VLM.value,
)
VLM = Method.L3B_VLM.value
MAX_EXAMPLES = 5  # distinct wordings kept per key: the shortest ones (the published order)


def extract_m3(d: Frame, promotion: Promotion) -> list[dict[str, Any]]:
    """One record per instruction key, most frequent first (then first seen, then key)."""
    r = (
        d.lazy()
        .filter(
            pl.col("node_id").is_not_null()
            & (pl.col("node_id") >= 0)
            & pl.col("instruction").is_not_null()
            & pl.col("resolution_method").is_in(RESOLVED)
            & pl.col("allowed").fill_null(True)
        )
        .select("instruction", "resolution_method", "node_id", *ORDER)
    )
    texts = distinct(r, "instruction")
    if not texts:
        return []
    keys = {text: " ".join(instruction_key(text)) for text in texts}
    r = r.with_columns(
        key=pl.col("instruction").replace_strict(keys, return_dtype=pl.String)
    ).filter(pl.col("key") != "")
    last = at_end(r.select("key", "resolution_method", *ORDER), ["key"], last=True)
    nodes, methods, per_key, last_methods, wordings = collect(
        r.group_by("key", "node_id").agg(
            n=pl.len(), vlm=(pl.col("resolution_method") == VLM).sum()
        ),
        r.group_by("key", "resolution_method").len(),
        r.group_by("key").agg(
            frequency=pl.len(),
            first_seen=pl.col("timestamp").min(),
            last_seen=pl.col("timestamp").max(),
        ),
        last.select("key", last_method="resolution_method"),
        # The distinct wordings per key as their own (streaming) query: a unique() inside
        # the group-by would collect every decision's instruction first.
        r.select("key", "instruction").unique(),
    )
    by_node = (
        nodes.sort(["key", "n", "node_id"], descending=[False, True, False])
        .group_by("key", maintain_order=True)
        .first()
        .rename({"node_id": "dominant", "n": "dominant_n", "vlm": "dominant_vlm"})
    )
    distribution: dict[str, dict[str, int]] = {}
    for key, method, n in methods.sort("key", "resolution_method").iter_rows():
        distribution.setdefault(key, {})[method] = n
    examples = wordings.group_by("key").agg(examples="instruction")
    per_key = (
        per_key.join(by_node, on="key")
        .join(last_methods, on="key")
        .join(examples, on="key")
        .sort(["frequency", "first_seen", "key"], descending=[True, False, False], nulls_last=True)
    )
    out: list[dict[str, Any]] = []
    for row in per_key.iter_rows(named=True):
        consistency = row["dominant_n"] / row["frequency"]
        ready = promotion.admits(row["frequency"], consistency, row["dominant_vlm"])
        out.append(
            {
                "instruction_key": row["key"].split(),
                "instruction_examples": sorted(row["examples"], key=lambda t: (len(t), t))[
                    :MAX_EXAMPLES
                ],
                "resolved_node_id": row["dominant"],
                "frequency": row["frequency"],
                "consistency": rounded(consistency),
                "method_distribution": distribution[row["key"]],
                "last_resolution_method": row["last_method"],
                "last_seen": row["last_seen"],
                "ready_for_l3a_promotion": ready,
            }
        )
    return out
