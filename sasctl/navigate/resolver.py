"""L3a: the seven-step deterministic resolver of Algorithm 1 (§4.2), compiled once per digest.

Steps, in order; the first that gives one unambiguous answer wins, otherwise escalate to L3b:
  0  M3 preference: Jaccard >= threshold against promoted examples, all matches on one node
  1  "node N" / "nodul N" naming an existing node
  2  a node name inside the instruction, or the instruction inside a node name: exactly one
  3  an obj_id inside the instruction: exactly one object
  4  attribute values inside the instruction: a single top-scoring object
  5  one class mentioned, with exactly one static instance
  6  a proximity word, one class with several instances: the instance nearest the pose

Beyond the paper: a negated instruction ("don't take me to the restroom") always escalates,
with the markers and the nodes it names; and near-ties never resolve (a rival node within
`M3_NEAR_TIE` Jaccard at Step 0; two instances within `PROXIMITY_NEAR_TIE_M` at Step 6).
`bench/baseline_resolver.py` transcribes the same cascade literally; results are identical.
"""

from __future__ import annotations

import re
import time
from collections import Counter
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

from sasctl.digest.load import LoadedDigest, PromotionEntry
from sasctl.env import Environment, euclidean
from sasctl.navigate import negation
from sasctl.navigate.labels import Labels
from sasctl.navigate.lexicon import synonym_index
from sasctl.navigate.m3index import M3Match, PreferenceIndex, example_tokens
from sasctl.navigate.text import normalize
from sasctl.navigate.types import Method, Pose, Resolution

# A rival node scoring within this Jaccard of the best Step 0 match makes the match ambiguous,
# even below the threshold: one token of paraphrase must not flip the destination.
M3_NEAR_TIE = 0.1
# POI coordinates are surveyed to 0.05 m (every value in the FIIR GeoJSON is a multiple of it):
# two instances whose distances differ by less cannot be ordered.
PROXIMITY_NEAR_TIE_M = 0.05
NODE_REF = re.compile(r"\b(?:node|nodul)\s+(\d+)\b")
# Negated-phrase to preference: the phrase's tokens (at least two) lie mostly inside an example.
_FORBID_MIN_SHARED = 2
_FORBID_MIN_COVER = 0.8

M3: Method = "L3a_m3_preference"
DET: Method = "L3a_deterministic"
ESC: Method = "escalate"


@lru_cache(maxsize=4096)
def _prepare(instruction: str) -> tuple[str, tuple[str, ...], frozenset[str]]:
    norm = normalize(instruction)
    return norm, tuple(norm.split()), example_tokens(norm)


def node_refs(norm: str) -> list[int]:
    """The N of every "node N" / "nodul N" in a normalised instruction, in order."""
    if "nod" not in norm:
        return []
    return [int(m) for m in NODE_REF.findall(norm)]


class Resolver:
    """Algorithm 1 over one environment and one set of promotions, compiled at construction."""

    def __init__(
        self,
        env: Environment,
        promotions: Sequence[PromotionEntry] = (),
        threshold: float | None = None,
    ) -> None:
        self.env = env
        self.threshold = env.policy.m3_jaccard_threshold if threshold is None else threshold
        self.promotions = tuple(promotions)
        self.labels = Labels(env)
        self._synonyms = synonym_index(self.labels)
        self._m3 = PreferenceIndex(self.promotions, max(0.0, self.threshold - M3_NEAR_TIE))

    @classmethod
    def from_digest(
        cls, env: Environment, digest: LoadedDigest, threshold: float | None = None
    ) -> Resolver:
        """A resolver over a loaded digest's promotions (none when the digest did not load)."""
        return cls(env, digest.promotions if digest.loaded else (), threshold)

    def resolve(self, instruction: str, pose: Pose | None = None) -> Resolution:
        """Run the cascade on one instruction; `pose` is needed only by Step 6."""
        t0 = time.perf_counter()
        norm, words, tokens = _prepare(instruction)
        out = self._cascade(instruction, norm, words, tokens, pose)
        ms = (time.perf_counter() - t0) * 1000.0
        return Resolution(
            instruction,
            out.node_id,
            out.node_name,
            out.method,
            out.step,
            out.reason,
            ms,
            out.match,
            out.candidates,
            out.negation_markers,
            out.forbidden_nodes,
        )

    # -- the cascade ---------------------------------------------------------------------------

    def _cascade(
        self,
        instruction: str,
        norm: str,
        words: tuple[str, ...],
        tokens: frozenset[str],
        pose: Pose | None,
    ) -> Resolution:
        if negation.has_marker(words):
            neg = negation.analyse(instruction)
            if neg is not None:
                return self._negated(instruction, neg)
        seen: dict[str, Any] = {}
        ambiguity: list[str] = []
        lab = self.labels

        # Step 0: M3 preference.
        if self._m3.size:
            hit = self._step0(tokens, seen, ambiguity)
            if hit is not None:
                match = {
                    "preference_idx": hit.preference_idx,
                    "jaccard_score": round(hit.score, 3),
                    "matched_example": hit.example,
                    "frequency": hit.frequency,
                    "threshold": self.threshold,
                }
                why = f"m3: Jaccard {hit.score:.3f} with preference {hit.preference_idx}"
                return self._answer(instruction, hit.node_id, M3, 0, why, seen, match)

        # Step 1: explicit node id.
        refs = node_refs(norm)
        if refs:
            seen["step1"] = refs
            existing = sorted({n for n in refs if n in self.env.nodes})
            if len(existing) == 1:
                return self._answer(instruction, existing[0], DET, 1, f"node {existing[0]}", seen)
            if len(existing) > 1:
                ambiguity.append(f"ambiguous_step1: nodes {_ids(existing)}")
            else:
                ambiguity.append(f"unknown_node: {_ids(refs)}")

        # Step 2: node name containment, either direction.
        named = lab.names.payloads(words)
        named.update(lab.name_spans.get(norm, ()))
        if named:
            seen["step2"] = sorted(lab.node_name(n) for n in named)
            if len(named) == 1:
                (nid,) = named
                why = f"node name {lab.node_name(nid)!r}"
                return self._answer(instruction, nid, DET, 2, why, seen)
            ambiguity.append("ambiguous_step2: " + ", ".join(seen["step2"]))

        # Step 3: obj_id containment.
        objs = lab.obj_ids.payloads(words)
        if objs:
            seen["step3"] = sorted(lab.poi(i).obj_id for i in objs)
            if len(objs) == 1:
                (i,) = objs
                p = lab.poi(i)
                return self._answer(
                    instruction, p.nearest_node_id, DET, 3, f"obj_id {p.obj_id!r}", seen
                )
            ambiguity.append("ambiguous_step3: " + ", ".join(seen["step3"]))

        # Step 4: attribute-value scoring; a single top scorer wins.
        attrs = lab.attributes.payloads(words)
        if attrs:
            score = Counter(i for i, _ in attrs)
            seen["step4"] = {lab.poi(i).obj_id: s for i, s in sorted(score.items())}
            top = max(score.values())
            best = sorted(i for i, s in score.items() if s == top)
            if len(best) == 1:
                p = lab.poi(best[0])
                why = f"attributes of {p.obj_id!r} (score {top})"
                return self._answer(instruction, p.nearest_node_id, DET, 4, why, seen)
            ambiguity.append(
                f"ambiguous_step4: {', '.join(lab.poi(i).obj_id for i in best)} (score {top})"
            )

        # Steps 5 and 6: one class mentioned.
        classes = lab.classes.payloads(words)
        if classes:
            seen["step5"] = sorted(classes)
            if len(classes) > 1:
                ambiguity.append("ambiguous_step5: classes " + ", ".join(sorted(classes)))
            else:
                (cls,) = classes
                inst = lab.instances[cls]
                if len(inst) == 1:
                    p = lab.poi(inst[0])
                    why = f"only {cls!r} is {p.obj_id!r}"
                    return self._answer(instruction, p.nearest_node_id, DET, 5, why, seen)
                if lab.proximity.payloads(words):
                    done = self._step6(instruction, cls, inst, pose, seen, ambiguity)
                    if done is not None:
                        return done
                else:
                    ambiguity.append(f"ambiguous_step5: {len(inst)} instances of {cls!r}")

        reason = ambiguity[0] if ambiguity else "no_match"
        return Resolution(instruction, None, None, ESC, None, reason, 0.0, None, seen)

    def _step0(
        self, tokens: frozenset[str], seen: dict[str, Any], ambiguity: list[str]
    ) -> M3Match | None:
        found = self._m3.matches(tokens)
        if not found:
            return None
        seen["step0"] = [_m3_seen(m) for m in found]
        hits = [m for m in found if m.score >= self.threshold]
        if not hits:
            return None
        nodes = {m.node_id for m in hits}
        if len(nodes) > 1:
            ambiguity.append(f"ambiguous_step0: nodes {_ids(sorted(nodes))}")
            return None
        best = hits[0]
        rival = next((m for m in found if m.node_id != best.node_id), None)
        if rival is not None and best.score - rival.score < M3_NEAR_TIE:
            ambiguity.append(
                f"near_tie_step0: node {best.node_id} {best.score:.3f}"
                f" vs node {rival.node_id} {rival.score:.3f}"
            )
            return None
        return best

    def _step6(
        self,
        instruction: str,
        cls: str,
        inst: tuple[int, ...],
        pose: Pose | None,
        seen: dict[str, Any],
        ambiguity: list[str],
    ) -> Resolution | None:
        lab = self.labels
        if pose is None:
            ambiguity.append(f"step6_needs_pose: nearest {cls!r} asked without a robot pose")
            return None
        ranked = sorted((euclidean(pose.x, pose.y, lab.poi(i).x, lab.poi(i).y), i) for i in inst)
        seen["step6"] = [
            {"obj_id": lab.poi(i).obj_id, "node_id": lab.poi(i).nearest_node_id, "distance_m": d}
            for d, i in ranked
        ]
        (d1, i1), (d2, i2) = ranked[0], ranked[1]
        if d2 - d1 < PROXIMITY_NEAR_TIE_M:
            ambiguity.append(
                f"near_tie_step6: {lab.poi(i1).obj_id} {d1:.2f} m"
                f" vs {lab.poi(i2).obj_id} {d2:.2f} m"
            )
            return None
        p = lab.poi(i1)
        why = f"nearest {cls!r} is {p.obj_id!r} at {d1:.2f} m"
        return self._answer(instruction, p.nearest_node_id, DET, 6, why, seen)

    def _answer(
        self,
        instruction: str,
        node_id: int,
        method: Method,
        step: int,
        reason: str,
        seen: dict[str, Any],
        match: dict[str, Any] | None = None,
    ) -> Resolution:
        name = self.env.nodes[node_id].name
        return Resolution(instruction, node_id, name, method, step, reason, 0.0, match, seen)

    # -- negation ------------------------------------------------------------------------------

    def _negated(self, instruction: str, neg: negation.Negation) -> Resolution:
        forbidden: set[int] = set()
        for m in neg.found:
            forbidden.update(self.nodes_named(m.scope))
        seen = {"negation": [{"marker": m.text, "scope": " ".join(m.scope)} for m in neg.found]}
        return Resolution(
            instruction,
            None,
            None,
            ESC,
            None,
            "negation",
            0.0,
            None,
            seen,
            neg.markers,
            tuple(sorted(forbidden)),
        )

    def nodes_named(self, scope: Sequence[str]) -> set[int]:
        """Every node a phrase names: by node id or name, obj_id, class, or promoted example."""
        words = [w for w in scope if w.isalnum() or "_" in w]
        if not words:
            return set()
        lab = self.labels
        nodes: set[int] = set()
        specific: list[tuple[int, int]] = []  # word spans already naming one place
        norm = " ".join(words)
        for n in node_refs(norm):
            if n in self.env.nodes:
                nodes.add(n)
        for s, e, ids in lab.names.find(words):
            nodes.update(ids)
            specific.append((s, e))
        nodes.update(lab.name_spans.get(norm, ()))
        for s, e, pois in lab.obj_ids.find(words):
            nodes.update(lab.poi(i).nearest_node_id for i in pois)
            specific.append((s, e))
        # A class word next to a specific name qualifies it ("lab cb204"), it does not widen it.
        # Attribute values narrow a class ("the women's restroom" is one of the two restrooms).
        attr_hits = lab.attributes.find(words)
        for s, e, classes in lab.classes.find(words) + self._synonyms.find(words):
            if any(s <= ce and e >= cs for cs, ce in specific):
                continue
            # ...but not by the class word itself ("exit" is also hall_exit's type).
            attrs = Counter(
                i for a, b, ps in attr_hits if b <= s or a >= e for i in {i for i, _ in ps}
            )
            for c in classes:
                inst = lab.instances[c]
                top = max(attrs.get(i, 0) for i in inst)
                nodes.update(lab.poi(i).nearest_node_id for i in inst if attrs.get(i, 0) == top)
        toks = example_tokens(norm)
        if len(toks) >= _FORBID_MIN_SHARED:
            need = max(_FORBID_MIN_SHARED, _FORBID_MIN_COVER * len(toks))
            nodes.update(self._m3.nodes_sharing(toks, need))
        return nodes


def _m3_seen(m: M3Match) -> dict[str, Any]:
    return {
        "preference_idx": m.preference_idx,
        "node_id": m.node_id,
        "jaccard": round(m.score, 3),
        "example": m.example,
    }


def _ids(ids: Sequence[int]) -> str:
    return ", ".join(str(i) for i in ids)
