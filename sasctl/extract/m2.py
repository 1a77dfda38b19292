"""M2 temporal patterns (§5.2): recurring visual observations per node, clustered by keywords.

Each node's `confirmation.scene_context` texts are reduced to keyword sets and clustered
greedily: every distinct keyword set, in order of first appearance, joins the cluster whose
leader (first set) it overlaps most with Jaccard >= 0.5, else it leads a new cluster. A cluster
with >= 3 observations and confidence (observations / visual observations at the node) >= 0.6
is a pattern. Pose-based confirmations carry no image, so they are not visual observations.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import polars as pl

from sasctl.extract.frame import (
    ORDER,
    Frame,
    at_end,
    collect,
    collect_one,
    distinct,
    in_order,
    rounded,
)
from sasctl.text import jaccard, tokenize

CLUSTER_JACCARD = 0.5
MIN_OBSERVATIONS = 3
MIN_CONFIDENCE = 0.6
DESCRIPTION_WORDS = 5
# Scene texts say where things stand ("plant sits beside wall"): these words describe no scene.
# The published descriptions ("baseboard left plant wall window") never keep them.
SCENE_STOPWORDS = frozenset({"sits", "sit", "sitting", "stands", "standing", "beside"})
NOT_VISUAL = "pose_based"


def keywords(text: str) -> frozenset[str]:
    """Keyword set of a scene text: content tokens minus placement verbs."""
    return tokenize(text) - SCENE_STOPWORDS


def _key(words: frozenset[str]) -> str:
    return " ".join(sorted(words))


def _cluster(sets: list[frozenset[str]]) -> list[int]:
    """Cluster index of each keyword set (given in first-appearance order)."""
    leaders: list[frozenset[str]] = []
    assigned: list[int] = []
    for s in sets:
        best, best_j = -1, CLUSTER_JACCARD
        for i, lead in enumerate(leaders):
            j = jaccard(s, lead)
            if j >= best_j and (best < 0 or j > best_j):
                best, best_j = i, j
        if best < 0:
            leaders.append(s)
            best = len(leaders) - 1
        assigned.append(best)
    return assigned


def _description(members: list[tuple[frozenset[str], int]]) -> list[str]:
    """The cluster's most frequent keywords (ties alphabetical), sorted."""
    freq: Counter[str] = Counter()
    for words, n in members:
        for w in words:
            freq[w] += n
    top = sorted(freq.items(), key=lambda kv: (-kv[1], kv[0]))[:DESCRIPTION_WORDS]
    return sorted(w for w, _ in top)


def _assign(sets: pl.DataFrame) -> pl.DataFrame:
    """(node_id, kw) -> cluster, per node in order of first appearance."""
    nodes: list[int] = []
    kws: list[str] = []
    clusters: list[int] = []
    for (node,), group in sets.group_by("node_id", maintain_order=True):
        keys = group["kw"].to_list()
        nodes += [int(node)] * len(keys)
        kws += keys
        clusters += _cluster([frozenset(k.split()) for k in keys])
    return pl.DataFrame(
        {"node_id": nodes, "kw": kws, "cluster": clusters},
        schema={"node_id": pl.Int64, "kw": pl.String, "cluster": pl.Int64},
    )


def extract_m2(d: Frame) -> list[dict[str, Any]]:
    """Patterns, highest confidence first (then node, then cluster)."""
    obs = (
        d.lazy()
        .filter(
            pl.col("node_id").is_not_null()
            & pl.col("scene_context").is_not_null()
            & pl.col("confirmation_method").ne_missing(NOT_VISUAL)
        )
        .select("node_id", "scene_context", "seq", *ORDER)
    )
    texts = distinct(obs, "scene_context")
    if not texts:
        return []
    kw = {t: _key(keywords(t)) for t in texts}
    obs = obs.with_columns(kw=pl.col("scene_context").replace_strict(kw, return_dtype=pl.String))
    keyed = obs.filter(pl.col("kw") != "")
    firsts = at_end(keyed.select("node_id", "kw", "scene_context", *ORDER), ["node_id", "kw"])
    totals, counts, first = collect(
        obs.group_by("node_id").len(),
        keyed.group_by("node_id", "kw").agg(n=pl.len()),
        firsts,
    )
    total = dict(totals.iter_rows())
    # Keyword sets per node in order of first appearance (the clustering's order).
    sets = (
        first.sort(["node_id", *ORDER], nulls_last=True)
        .select("node_id", "kw", sample="scene_context")
        .join(counts, on=["node_id", "kw"], maintain_order="left")
    )
    sets = sets.join(_assign(sets), on=["node_id", "kw"], how="left", maintain_order="left")
    members = collect_one(
        obs.join(sets.select("node_id", "kw", "cluster").lazy(), on=["node_id", "kw"])
        .group_by("node_id", "cluster")
        .agg(n=pl.len(), seqs=in_order("seq").drop_nulls(), last=pl.col("timestamp").max())
    )
    found: list[tuple[tuple[float, int, int], dict[str, Any]]] = []
    for m in members.iter_rows(named=True):
        node, n = m["node_id"], m["n"]
        conf = n / total[node]
        if n < MIN_OBSERVATIONS or conf < MIN_CONFIDENCE:
            continue
        own = sets.filter((pl.col("node_id") == node) & (pl.col("cluster") == m["cluster"]))
        words = _description(
            [(frozenset(k.split()), c) for k, c in own.select("kw", "n").iter_rows()]
        )
        found.append(
            (
                (-conf, node, m["cluster"]),
                {
                    "pattern_id": f"pattern_node{node}_c{m['cluster']}",
                    "node_id": node,
                    "description": " ".join(words),
                    "keywords": words,
                    "sample_text": own["sample"][0],
                    "confidence": rounded(conf),
                    "observations": n,
                    "total_visits": total[node],
                    "evidence_seqs": m["seqs"],
                    "last_updated": m["last"],
                },
            )
        )
    return [rec for _, rec in sorted(found, key=lambda kv: kv[0])]
