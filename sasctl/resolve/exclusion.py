"""The places a negated phrase names: "don't take me to the restroom" excludes nodes 0 and 4.

The resolver escalates every negated instruction; these nodes travel with the escalation
(`Resolution.forbidden_nodes`) so L3b and the validator can keep away from them. Naming is
generous with synonyms and Romanian words (`lexicon`), but a class word beside a specific name
("lab cb204") only qualifies that name, and attribute values narrow a class ("the women's
restroom" is one restroom, not both).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from sasctl.resolve.labels import Labels
from sasctl.resolve.lexicon import synonym_index
from sasctl.resolve.m3index import PreferenceIndex, example_tokens
from sasctl.resolve.refs import node_refs

# Negated phrase -> promoted example: the phrase's tokens (at least two) lie mostly inside it.
MIN_SHARED = 2
MIN_COVER = 0.8
# Words of motion say how to get there, not where: "hold off on going somewhere I can sit and
# relax" names the "somewhere I can sit and relax" promotion, and "going" must not dilute it.
MOTION = frozenset(
    "go going goes take taking bring bringing head heading enter entering walk walking "
    "move moving drive driving lead leading send sending visit visiting".split()
)


class Exclusions:
    """Names of places compiled once per resolver: labels, synonyms and promoted examples."""

    def __init__(self, labels: Labels, m3: PreferenceIndex) -> None:
        self.labels = labels
        self.m3 = m3
        self.synonyms = synonym_index(labels)

    def nodes_named(self, scope: Sequence[str]) -> set[int]:
        """Every node a phrase names: by node id or name, obj_id, class, or promoted example."""
        words = [w for w in scope if w.isalnum() or "_" in w]
        if not words:
            return set()
        lab = self.labels
        nodes: set[int] = set()
        specific: list[tuple[int, int]] = []  # word spans already naming one place
        norm = " ".join(words)
        nodes.update(n for n in node_refs(norm) if n in lab.env.nodes)
        for s, e, ids in lab.names.find(words):
            nodes.update(ids)
            specific.append((s, e))
        nodes.update(lab.name_spans.get(norm, ()))
        for s, e, pois in lab.obj_ids.find(words):
            nodes.update(lab.poi(i).nearest_node_id for i in pois)
            specific.append((s, e))
        attr_hits = lab.attributes.find(words)
        for s, e, classes in lab.classes.find(words) + self.synonyms.find(words):
            if any(s <= ce and e >= cs for cs, ce in specific):
                continue
            # Attributes narrow the class, but not the class word itself ("exit" is also
            # hall_exit's type).
            attrs = Counter(
                i for a, b, ps in attr_hits if b <= s or a >= e for i in {i for i, _ in ps}
            )
            for c in classes:
                inst = lab.instances[c]
                top = max(attrs.get(i, 0) for i in inst)
                nodes.update(lab.poi(i).nearest_node_id for i in inst if attrs.get(i, 0) == top)
        toks = example_tokens(norm) - MOTION
        if len(toks) >= MIN_SHARED:
            nodes.update(self.m3.nodes_sharing(toks, max(MIN_SHARED, MIN_COVER * len(toks))))
        return nodes
