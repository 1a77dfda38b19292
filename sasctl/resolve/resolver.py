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

import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from sasctl.audit.method import Method
from sasctl.digest.load import LoadedDigest, PromotionEntry
from sasctl.env import Environment, Poi, Pose
from sasctl.resolve import negation
from sasctl.resolve.exclusion import Exclusions
from sasctl.resolve.labels import Labels
from sasctl.resolve.m3index import PreferenceIndex
from sasctl.resolve.refs import NODE_REF, node_refs, node_refs_of
from sasctl.resolve.types import Cascade, Resolution
from sasctl.text import STOPWORDS, normalize_nocache

if TYPE_CHECKING:
    from sasctl.resolve.plain import PlainRequests
    from sasctl.resolve.semantic.step import SemanticStep
    from sasctl.resolve.semantic.targets import Verdict

# A rival node scoring within this Jaccard of the best Step 0 match makes the match ambiguous,
# even below the threshold: one token of paraphrase must not flip the destination.
M3_NEAR_TIE = 0.1
# POI coordinates are surveyed to 0.05 m (every value in the FIIR GeoJSON is a multiple of it):
# two instances whose distances differ by less cannot be ordered.
PROXIMITY_NEAR_TIE_M = 0.05

M3, DET, ESC = Method.M3_PREFERENCE, Method.DETERMINISTIC, Method.ESCALATE
SEM = Method.SEMANTIC
SEMANTIC_STEP = 7  # the step after Algorithm 1's Steps 0-6
# Steps from here on answer a place the instruction names (node name, obj_id, attributes, class);
# with the semantic cascade their answer is checked against what the rest of it asks for.
GUARDED_STEP = 2
# Steps that answer a name ("cb204", "hall entry", Step 4's "the women's toilet"): after
# "from"/"near"/"by" it is a landmark. Steps 5-6 match a class, which the guards check instead.
LANDMARK_STEPS = (2, 3, 4)
# `resolve_all`: rounds of setting back the lines whose rewrites need texts not embedded yet.
DEFER_ROUNDS = 2

# What a step hands back: node, method, step, reason, match (the cascade adds the rest).
_Hit = tuple[int, Method, int, str, dict[str, Any] | None]


@lru_cache(maxsize=4096)
def _prepare(instruction: str) -> tuple[str, tuple[str, ...], frozenset[str]]:
    norm = normalize_nocache(instruction)  # this cache is the only one on the hot path
    words = tuple(norm.split())
    # The normalised text holds only word characters and single spaces, so its words are the
    # \w+ runs `tokenize` would find: Step 0 tokens are the words minus the stop words.
    return norm, words, frozenset(words).difference(STOPWORDS)


class Resolver:
    """Algorithm 1 over one environment and one set of promotions, compiled at construction."""

    def __init__(
        self,
        env: Environment,
        promotions: Sequence[PromotionEntry] = (),
        threshold: float | None = None,
        semantic: bool = False,
    ) -> None:
        self.env = env
        self.threshold = env.policy.m3_jaccard_threshold if threshold is None else threshold
        self.promotions = tuple(promotions)
        # A promotion naming a node the map lacks could only send the robot nowhere (§5.4: a
        # wrongly shaped digest is a warning); the rest keep their digest positions, which
        # are the preference_idx the logs' m3_match_info carries.
        indexed = list(enumerate(self.promotions))
        self.dropped = tuple((i, p) for i, p in indexed if p.node_id not in env.nodes)
        kept = [(i, p) for i, p in indexed if p.node_id in env.nodes]
        self.labels = Labels(env)
        self._m3 = PreferenceIndex(kept, max(0.0, self.threshold - M3_NEAR_TIE))
        self._exclusions = Exclusions(self.labels, self._m3)
        self._live: tuple[tuple[tuple[Poi, Any], ...], Resolver] | None = None
        # `semantic` adds the step after Steps 0-6 (the default is the paper's Algorithm 1). It
        # is built, and its model loaded, only when an instruction first reaches it, so that an
        # instruction Steps 0-6 answer costs exactly what it did before the step existed.
        self.semantic_enabled = semantic
        self._kept = kept
        self._semantic: SemanticStep | None = None
        self._plain: PlainRequests | None = None

    @property
    def semantic(self) -> SemanticStep | None:
        """The semantic step (built on first use), or None with the paper cascade."""
        if self._semantic is None and self.semantic_enabled:
            from sasctl.resolve.semantic.step import SemanticStep

            self._semantic = SemanticStep(self.env, self._kept)
        return self._semantic

    @classmethod
    def from_digest(
        cls,
        env: Environment,
        digest: LoadedDigest,
        threshold: float | None = None,
        semantic: bool = False,
    ) -> Resolver:
        """A resolver over a loaded digest's promotions (none when the digest did not load)."""
        return cls(env, digest.promotions if digest.loaded else (), threshold, semantic)

    def with_objects(self, objects: tuple[Poi, ...]) -> Resolver:
        """This resolver over the static POIs plus live objects (the v4.8 filter's admitted ones).

        The admitted set rarely changes between decisions, so the last compiled one is kept.
        """
        if not objects:
            return self
        key = tuple((p, p.attributes.get("confidence")) for p in objects)
        if self._live is None or self._live[0] != key:
            live = Resolver(self.env.with_objects(objects), self.promotions, self.threshold,
                            self.semantic_enabled)  # fmt: skip
            # A derived world has no cache key: its indexes are built here, not lazily inside
            # the next resolve(), whose logged resolve_ms is the cascade's own time.
            live.labels.complete()
            self._live = (key, live)
        return self._live[1]

    def dropped_warning(self, source: str = "digest") -> str | None:
        """One line naming the promotions ignored for pointing at unknown nodes, if any."""
        if not self.dropped:
            return None
        idx = _ids([i for i, _ in self.dropped])
        nodes = _ids(sorted({p.node_id for _, p in self.dropped}))
        return (
            f"{source}: {len(self.dropped)} promotion(s) ignored (preference_idx {idx}):"
            f" node(s) {nodes} not in the route graph"
        )

    def resolve(
        self,
        instruction: str,
        pose: Pose | None = None,
        explain: bool = False,
        semantic: bool | None = None,
        avoid: frozenset[int] = frozenset(),
        read_negation: bool = True,
    ) -> Resolution:
        """Run the cascade on one instruction; `pose` is needed only by Step 6.

        `explain` fills `Resolution.candidates` with what each step saw; without it the
        cascade does no diagnostic work (Step 6 would otherwise list every instance).
        `semantic=False` runs Algorithm 1 alone on a semantic resolver. `avoid`: nodes a
        negation excluded (the semantic cascade re-resolving what the negation leaves).
        `read_negation=False`: its markers negate no place (`semantic.negscope`). The semantic
        cascade never answers a place the instruction says is unavailable ("the chair is
        taken"): that escalates, the place among the forbidden nodes."""
        res = self._resolve(instruction, pose, explain, semantic, avoid, read_negation)
        use_semantic = self.semantic_enabled if semantic is None else semantic
        if not use_semantic or res.node_id is None:
            return res
        from sasctl.resolve.unavailable import unavailable_clauses, what_ran_out

        gone: set[int] = set()
        for clause in unavailable_clauses(instruction):
            named = self._exclusions.nodes_named(clause)
            out = what_ran_out(clause)
            if not named and out is not None and self.semantic is not None:
                # "the red cylinder on the wall is empty": what it means, as a negation's.
                named = set(self.semantic.negated_nodes([out]))
            gone |= named
        if res.node_id not in gone:
            return res
        why = f"unavailable: the instruction says {_ids(sorted(gone))} cannot be used"
        return replace(res, node_id=None, node_name=None, method=ESC, step=None, reason=why,
                       match=None, rewrites=(), resolved_text=None,
                       forbidden_nodes=tuple(sorted(gone | set(res.forbidden_nodes))))  # fmt: skip

    def _resolve(
        self,
        instruction: str,
        pose: Pose | None,
        explain: bool,
        semantic: bool | None,
        avoid: frozenset[int],
        read_negation: bool,
    ) -> Resolution:
        use_semantic = self.semantic_enabled if semantic is None else semantic
        t0 = time.perf_counter()
        norm, words, tokens = _prepare(instruction)
        seen: dict[str, Any] = {}
        note = seen if explain else None
        if read_negation and negation.has_marker(words):
            neg = negation.analyse(instruction)
            if neg is not None:
                forbidden: set[int] = set()
                for m in neg.found:
                    forbidden.update(self._exclusions.nodes_named(m.scope))
                if explain:
                    seen["negation"] = [
                        {"marker": m.text, "scope": " ".join(m.scope)} for m in neg.found
                    ]
                if use_semantic:
                    kept = self._negated_rest(instruction, neg, forbidden, pose, explain, t0)
                    if kept is not None:
                        return kept
                ms = (time.perf_counter() - t0) * 1000.0
                return Resolution(instruction, None, None, ESC, None, "negation", ms, None,
                                  seen, neg.markers, tuple(sorted(forbidden)))  # fmt: skip
        ambiguity: list[str] = []
        refs = node_refs_of(instruction, norm, words)  # signed: the text has the sign
        hit = self._cascade(norm, words, tokens, refs, pose, note, ambiguity)
        ms = (time.perf_counter() - t0) * 1000.0
        if hit is None:
            reason = ambiguity[0] if ambiguity else "no_match"
            # A "node N" is Step 1's alone: an unknown or ambiguous one is never guessed at.
            if use_semantic and not refs:
                return self._semantic_step(instruction, pose, reason, note, t0, avoid)
            return Resolution(
                instruction, None, None, ESC, None, reason, ms, None, seen, node_refs=refs
            )
        node, method, step, why, match = hit
        if node in avoid:
            ms = (time.perf_counter() - t0) * 1000.0
            reason = f"negated: {why} is what the instruction excludes"
            return Resolution(instruction, None, None, ESC, None, reason, ms, None, seen)
        checked = use_semantic and step >= GUARDED_STEP
        if checked and not self._asks_by_name(instruction, words, node, step):
            clause = self._clause_guard(instruction, node, step, why, pose, explain, t0, avoid)
            if clause is not None:
                return clause
            guarded = self._semantic_guard(
                instruction, node, step, why, note, t0, (pose, explain, avoid)
            )
            if guarded is not None:
                return guarded
        name = self.env.nodes[node].name
        return Resolution(
            instruction, node, name, method, step, why, ms, match, seen, node_refs=refs
        )

    # -- the cascade ---------------------------------------------------------------------------

    def _cascade(
        self,
        norm: str,
        words: tuple[str, ...],
        tokens: frozenset[str],
        refs: tuple[int, ...],
        pose: Pose | None,
        seen: dict[str, Any] | None,
        ambiguity: list[str],
    ) -> _Hit | None:
        """Steps 0-6; `seen` (None unless explaining) collects what each step saw."""
        lab = self.labels
        # Step 0: M3 preference.
        if self._m3.size and tokens:
            hit = self._step0(tokens, seen, ambiguity)
            if hit is not None:
                return hit

        # Step 1: explicit node id.
        if refs:
            if seen is not None:
                seen["step1"] = list(refs)
            existing = sorted({n for n in refs if n in self.env.nodes})
            if len(existing) == 1:
                return existing[0], DET, 1, f"node {existing[0]}", None
            if existing:
                ambiguity.append(f"ambiguous_step1: nodes {_ids(existing)}")
            else:
                ambiguity.append(f"unknown_node: {_ids(refs)}")

        # Step 2: node name containment, either direction.
        named = lab.names.payloads(words)
        reverse = lab.name_spans.get(norm)
        if reverse:
            named.update(reverse)
        if named:
            if len(named) == 1:
                (nid,) = named
                if seen is not None:
                    seen["step2"] = [lab.node_name(nid)]
                return nid, DET, 2, f"node name {lab.node_name(nid)!r}", None
            names = sorted(lab.node_name(n) for n in named)
            if seen is not None:
                seen["step2"] = names
            ambiguity.append("ambiguous_step2: " + ", ".join(names))

        # Step 3: obj_id containment.
        objs = lab.obj_ids.payloads(words)
        if objs:
            if len(objs) == 1:
                (i,) = objs
                p = lab.poi(i)
                if seen is not None:
                    seen["step3"] = [p.obj_id]
                return p.nearest_node_id, DET, 3, f"obj_id {p.obj_id!r}", None
            ids = sorted(lab.poi(i).obj_id for i in objs)
            if seen is not None:
                seen["step3"] = ids
            ambiguity.append("ambiguous_step3: " + ", ".join(ids))

        # Step 4: attribute-value scoring; a single top scorer wins.
        attrs = lab.attributes.payloads(words)
        if attrs:
            score = Counter(i for i, _ in attrs)
            if seen is not None:
                seen["step4"] = {lab.poi(i).obj_id: s for i, s in sorted(score.items())}
            top = max(score.values())
            best = sorted(i for i, s in score.items() if s == top)
            if len(best) == 1:
                p = lab.poi(best[0])
                return p.nearest_node_id, DET, 4, f"attributes of {p.obj_id!r} (score {top})", None
            tied = ", ".join(lab.poi(i).obj_id for i in best)
            ambiguity.append(f"ambiguous_step4: {tied} (score {top})")

        # Steps 5 and 6: one class mentioned.
        classes = lab.classes.payloads(words)
        if not classes:
            return None
        if seen is not None:
            seen["step5"] = sorted(classes)
        if len(classes) > 1:
            ambiguity.append("ambiguous_step5: classes " + ", ".join(sorted(classes)))
            return None
        (cls,) = classes
        inst = lab.instances[cls]
        if len(inst) == 1:
            p = lab.poi(inst[0])
            return p.nearest_node_id, DET, 5, f"only {cls!r} is {p.obj_id!r}", None
        if not lab.proximity.payloads(words):
            ambiguity.append(f"ambiguous_step5: {len(inst)} instances of {cls!r}")
            return None
        return self._step6(cls, pose, seen, ambiguity)

    def resolve_all(
        self, instructions: Sequence[str], pose: Pose | None = None, explain: bool = False
    ) -> list[Resolution]:
        """`resolve` each instruction; with the semantic step, everything it will embed is
        embedded first in batches (one model call per batch, not per line), and each line's
        `resolve_ms` carries its share of the batch."""
        if not self.semantic_enabled or len(instructions) < 2:
            return [self.resolve(i, pose, explain) for i in instructions]
        first = [self.resolve(i, pose, semantic=False) for i in instructions]
        if not any(self._reaches_step(i, r) for i, r in zip(instructions, first, strict=True)):
            # No step to build: Algorithm 1's answers are the cascade's (only `--explain`'s
            # candidates differ, so only then is each line resolved again).
            return [self.resolve(i, pose, explain) for i in instructions] if explain else first
        step = self.semantic
        assert step is not None
        from sasctl.resolve.semantic.step import Deferred  # the step is built: no new import

        need: list[list[str]] = []
        for i, r in zip(instructions, first, strict=True):
            if r.node_id is None and r.reason != "negation" and not r.node_refs:
                need.append(step.texts(i))
            elif r.step is not None and r.node_id is not None and self._reaches_step(i, r):
                landmark = r.step in LANDMARK_STEPS and step.landmark(i, r.node_id) is not None
                text = None if landmark else step.guard_text(i, r.node_id)
                need.append([] if text is None else [text])
            else:
                need.append([])
        step.load()
        t0 = time.perf_counter()
        step.embed([t for ts in need for t in ts])
        embed_s = time.perf_counter() - t0
        out: list[Resolution | None] = [None] * len(instructions)
        pending = list(range(len(instructions)))
        # A line whose rewrites need texts not embedded yet is set back and resolved again once
        # they are embedded together; the last round embeds as it goes (a rewrite of a rewrite).
        for last in [False] * DEFER_ROUNDS + [True]:
            missed: list[str] = []
            retry: list[int] = []
            for k in pending:
                if last:
                    out[k] = self.resolve(instructions[k], pose, explain)
                    continue
                with step.deferring(missed):
                    try:
                        out[k] = self.resolve(instructions[k], pose, explain)
                    except Deferred as d:
                        need[k].extend(d.texts)
                        retry.append(k)
            t0 = time.perf_counter()
            step.embed(missed)
            embed_s += time.perf_counter() - t0
            pending = retry
            if not pending:
                break
        share = embed_s * 1000.0 / max(1, sum(map(len, need)))
        done = [r for r in out if r is not None]
        return [
            replace(r, resolve_ms=r.resolve_ms + share * len(ts)) if ts else r
            for r, ts in zip(done, need, strict=True)
        ]

    def _reaches_step(self, instruction: str, r: Resolution) -> bool:
        """Whether the semantic cascade would use the step on an instruction Algorithm 1
        resolved as `r`: to answer what it escalated (not a "node N"), or to guard its answer."""
        if r.node_id is None:
            return not r.node_refs
        if r.step is None or r.step < GUARDED_STEP:
            return False
        return not self._asks_by_name(instruction, _prepare(instruction)[1], r.node_id, r.step)

    def _asks_by_name(self, instruction: str, words: tuple[str, ...], node: int, step: int) -> bool:
        """A plain request for a node by its name, which the guards leave as it is, so the
        semantic step is not built for it (see `resolve.plain`)."""
        if self._plain is None:
            from sasctl.resolve.plain import PlainRequests  # only the semantic cascade asks

            self._plain = PlainRequests(self.env, self.labels)
        plain = self._plain
        return plain.asks_by_name(instruction, words, node, step) and plain.own_classes(
            words, self._answered_classes(node, step, words)
        )

    def _clause_guard(
        self,
        instruction: str,
        node: int,
        step_no: int,
        why: str,
        pose: Pose | None,
        explain: bool,
        t0: float,
        avoid: frozenset[int],
    ) -> Resolution | None:
        """A Step 2-6 answer the instruction's clause structure says is not what it asks for
        (semantic cascade only): the place is named only outside the goal clause (then the goal
        clause alone is resolved), is not of the class the instruction names, or is a class
        named with a possessive ("my lab")."""
        step = self.semantic
        assert step is not None
        goal = step.outside_goal(instruction, node)
        if goal is not None:
            before_ms = (time.perf_counter() - t0) * 1000.0
            sub = self.resolve(goal, pose, explain, semantic=True, avoid=avoid)
            ms = before_ms + sub.resolve_ms  # without a model load, as every step's time
            if sub.node_id is not None and sub.semantic and "target" in sub.semantic:
                # The instance may be named outside the goal clause: "I need to change my baby's
                # diaper, the women's restroom would do".
                named = step.named_nodes(instruction, sub.semantic["target"])
                if len(named) > 1 or (named and sub.node_id not in named):
                    reason = f"mentioned: {why} is outside the goal clause {goal!r}; {sub.reason}"
                    reason += f", but it names node(s) {_ids(sorted(named))}"
                    return Resolution(instruction, None, None, ESC, None, reason, ms, None,
                                      sub.candidates, semantic=sub.semantic)  # fmt: skip
            if sub.node_id is not None:
                return _rewritten(sub, instruction, ("goal_clause", goal),
                                  f"goal clause {goal!r}: {sub.reason}", ms)  # fmt: skip
            reason = f"mentioned: {why} is outside the goal clause {goal!r}; {sub.reason}"
            return Resolution(instruction, None, None, ESC, None, reason, ms, None,
                              sub.candidates, semantic=sub.semantic)  # fmt: skip
        words = _prepare(instruction)[1]
        # A goal clause naming the answer is what is asked ("the toilets were busy, so just
        # take me to CB203's main entrance"): a class named in an aside conflicts with nothing.
        asked_in = step.goal_naming(instruction, node) or instruction
        wanted = (
            step.class_conflict(asked_in, self._answered_classes(node, step_no, words))
            if step_no < 5
            else None
        )
        mine = step.possessive(words) if step_no >= 5 else None
        if wanted is None and mine is None:
            return None
        load_ms = 0.0
        if wanted is not None:
            load_ms = step.load()  # once per process, kept out of resolve_ms as elsewhere
            asked = step.asked_classes(instruction)
            v = step.placed(instruction, asked, pose, avoid)
            if v is None:
                near = node if step.placed_by(instruction, node) else None
                v = step.within_class(instruction, asked, near, avoid)
            if v is not None and v.node_id is not None:
                return self._asked_class(instruction, v, f"Step {step_no}: {why}", t0, load_ms)
        ms = (time.perf_counter() - t0) * 1000.0 - load_ms
        if wanted is not None:
            reason = f"class_conflict: {why}, but it asks for a {wanted}"
        else:
            reason = f"vague_possessive: {why}, but {mine!r} is not one place of the map"
        return Resolution(instruction, None, None, ESC, None, reason, ms, None, {})

    def _negated_rest(
        self,
        instruction: str,
        neg: negation.Negation,
        forbidden: set[int],
        pose: Pose | None,
        explain: bool,
        t0: float,
    ) -> Resolution | None:
        """A negated instruction that also says what it wants ("not the chair, take me to the
        radiator", "any lab except CB204"), semantic cascade only: what the negation leaves is
        resolved, never to a node it excludes (by name, by the part of a room it names, or by
        meaning: `negated_nodes`). None: nothing is left to answer, or the answer would be
        excluded; then it escalates."""
        from sasctl.resolve.semantic.areas import excluded_by_area
        from sasctl.resolve.semantic.clauses import asks_for_place, states_need, without_its
        from sasctl.resolve.semantic.negscope import excludes_nothing, points_back
        from sasctl.resolve.semantic.other import only_other, other_node

        step = self.semantic
        assert step is not None
        states = excludes_nothing(neg)
        if states is not None:
            return self._negates_no_place(instruction, neg, states, pose, explain, t0)
        rest = negation.remainder(instruction)
        if rest is None:
            return None
        back = points_back(normalize_nocache(rest).split())
        other = only_other(normalize_nocache(rest).split())  # "..., the other one"
        if back:
            # "don't use the back door of CB203, take me to its main entrance": "its" is the
            # room the negation named, so a part of a room is that room's part; anything else
            # said of "it" is unknown, and escalates.
            part = step.part_of_room(rest, [m.scope for m in neg.found])
            if part is None:
                return None
            rest = part
        elif not other and not step.asks_something(rest):
            return None
        load_ms = step.load()  # once per process, kept out of resolve_ms as elsewhere
        avoid: set[int] = set()
        placed: str | None = None  # the class whose instances in an area were excluded
        for m in neg.found:
            if m.interjection:
                continue  # "no, ...": excludes nothing by itself
            # Each negated phrase must exclude something known (by name or by meaning) and
            # not an area ("near the windows"): else what it excludes is unknown, and L3b asks.
            if m.text in negation.AREA_MARKERS:
                return None  # "away from the windows" excludes an area, not nodes
            said = step.english_words_of(m.scope)
            # "any plant except the ones on the south wall": the class's instances in that area.
            kinds = step.asked_classes(" ".join(said)) or step.asked_classes(rest)
            area = excluded_by_area(self.env.pois, said, kinds)
            if area:
                avoid |= area
                (placed,) = kinds
                continue
            # "la cb203", glossed "to cb203": a name is also named without its function words.
            named = self._exclusions.nodes_named(said) or self._exclusions.nodes_named(
                [w for w in said if w not in STOPWORDS]
            )
            by_role = step.part_named(said)  # "not the exit of CB203": CB203's exit side too
            role = {by_role} if by_role is not None else set()
            # By meaning only what names no place, nor a room's part by its role: the model
            # reads "cb203" as CB202's lab, "the back door of cb203" as its entrance.
            named = named or role or set(step.negated_nodes([m.scope]))
            if not named and step.absent(m.scope):
                continue  # "forget the library": a place the building lacks, nothing to avoid
            if not named or step.vague_exclusion(m.scope):
                return None
            avoid |= named | role
        before_ms = (time.perf_counter() - t0) * 1000.0 - load_ms
        if other:
            negated = [w for m in neg.found for w in step.english_words_of(m.scope)]
            left = other_node(self.env, frozenset(avoid), negated)
            if left is None:
                return None
            rest = self.env.nodes[left].name
        elif not back:
            rest = without_its(rest)
            rest = step.part_of_room(rest, [m.scope for m in neg.found]) or rest
        kind = step.cued_class(rest, frozenset(avoid))
        if placed is not None:
            # "not the south-wall plants, the easternmost one up north": "one" is a plant.
            if not step.asked_classes(rest):
                ones = not {"ones", "those", "cele", "cei"}.isdisjoint(
                    normalize_nocache(rest).split()
                )
                rest = f"{rest} {placed}{'s' if ones else ''}"
        elif kind is not None:  # "not the women's toilet, I'm a man": the man's restroom
            rest = f"{rest} {kind}"
        sub = self.resolve(rest, pose, explain, semantic=True, avoid=frozenset(avoid))
        if sub.node_id is None or sub.node_id in avoid:
            return None
        # What is left must ask for something, or name a place ("not the hall exit, the hall
        # entrance", "not the gents, the other toilet"): "I'm not looking for the extinguisher,
        # relax" asks for nothing.
        names = step.names_place(normalize_nocache(rest).split())
        asked = asks_for_place(rest) or bool(names) or (sub.step is not None and sub.step <= 5)
        # A statement of the speaker's state ("forget the plants, I'm freezing") is weaker: the
        # model's match must clear the threshold by the margin too ("I'm busy" must not).
        tun = step.tunables
        score = (sub.semantic or {}).get("score", 0.0)
        stated = states_need(rest) and score >= tun.threshold + tun.margin
        if not asked and not stated:
            return None
        gone = _ids(sorted(avoid)) or "no place of the map"
        why = f"negation {', '.join(neg.markers)} excludes {gone}; rest {rest!r}"
        return _rewritten(sub, instruction, ("negation_remainder", rest), f"{why}: {sub.reason}",
                          before_ms + sub.resolve_ms, negation_markers=neg.markers,
                          forbidden_nodes=tuple(sorted(avoid)))  # fmt: skip

    def _negates_no_place(
        self,
        instruction: str,
        neg: negation.Negation,
        states: tuple[negation.Marker, ...],
        pose: Pose | None,
        explain: bool,
        t0: float,
    ) -> Resolution | None:
        """An instruction whose markers negate a state or a verb of finding ("I can't stand any
        longer", "I don't know where the toilet is"): resolved whole, as if unmarked, unless a
        state's scope names a place ("I can't stay in CB204" excludes it)."""
        step = self.semantic
        assert step is not None
        for m in states:
            said = step.english_words_of(m.scope)
            if self._exclusions.nodes_named(said) or step.names_place(said):
                return None  # "I can't stay in CB204", "I can't see the window" exclude it
        # A state said of a place ("the chair isn't comfortable", "the men's room doesn't
        # work") dismisses that place: read as an exclusion, it escalates.
        for m in neg.found:
            before = negation.words_before(instruction, m)
            if before and before[-1] in RELATIVE:
                continue  # "the window that doesn't close properly": which one, not a dismissal
            said = step.english_words_of(before)
            if not m.interjection and (
                self._exclusions.nodes_named(said) or step.names_place(said)
            ):
                return None
        before_ms = (time.perf_counter() - t0) * 1000.0
        sub = self.resolve(instruction, pose, explain, semantic=True, read_negation=False)
        if sub.node_id is None:
            return None
        why = f"negation {', '.join(neg.markers)} excludes no place: {sub.reason}"
        return _rewritten(sub, instruction, ("negation_remainder", instruction), why,
                          before_ms + sub.resolve_ms, negation_markers=neg.markers)  # fmt: skip

    def _step4_tie(self, instruction: str) -> list[int]:
        """The POIs Step 4 tied between (empty when it did not tie)."""
        score = Counter(i for i, _ in self.labels.attributes.payloads(_prepare(instruction)[1]))
        top = max(score.values(), default=0)
        tied = sorted(i for i, s in score.items() if s == top)
        return tied if len(tied) > 1 else []

    def _answered_classes(self, node: int, step_no: int, words: tuple[str, ...]) -> frozenset[str]:
        """The classes of what Step 2, 3 or 4 answered: the POI Steps 3-4 matched (not every
        POI at its node: plant_3 and the south window share one), or the POIs at Step 2's node."""
        lab = self.labels
        if step_no == 3:
            idx = list(lab.obj_ids.payloads(words))
        elif step_no == 4:
            score = Counter(i for i, _ in lab.attributes.payloads(words))
            idx = [i for i, s in score.items() if s == max(score.values())]
        else:
            return frozenset(p.class_name for p in self.env.pois if p.nearest_node_id == node)
        return frozenset(lab.poi(i).class_name for i in idx)

    def _semantic_guard(
        self,
        instruction: str,
        node: int,
        step_no: int,
        why: str,
        seen: dict[str, Any] | None,
        t0: float,
        context: tuple[Pose | None, bool, frozenset[int]],
    ) -> Resolution | None:
        """A Step 2-6 answer the semantic step says names a place the instruction does not ask
        for (only with the semantic cascade; Algorithm 1 alone never runs this)."""
        step = self.semantic
        assert step is not None
        unlike = step.another(instruction, node) if step_no in LANDMARK_STEPS else None
        if unlike is not None:  # "CB204 is too crowded, find me another lab"
            ms = (time.perf_counter() - t0) * 1000.0
            reason = f"another: {why}, but it asks for another {unlike}"
            return Resolution(instruction, None, None, ESC, None, reason, ms, None, seen or {})
        if step_no in LANDMARK_STEPS:
            placed = self._placed(instruction, node, step_no, why, t0, context)
            if placed is not None:
                return placed
        word = step.landmark(instruction, node) if step_no in LANDMARK_STEPS else None
        if word is not None:
            kept = self._landmark_rest(instruction, node, word, why, t0, context)
            if kept is not None:
                return kept
            ms = (time.perf_counter() - t0) * 1000.0
            reason = f"landmark: {why}, but {word!r} makes it a landmark, not the destination"
            return Resolution(instruction, None, None, ESC, None, reason, ms, None, seen or {})
        if step.guard_text(instruction, node) is None:
            return None  # nothing left once the names are gone: no model needed
        first = step.load_ms is None
        t1 = time.perf_counter()
        step.load()
        load_ms = (time.perf_counter() - t1) * 1000.0 if first else 0.0
        other = step.guard(instruction, node)
        if other is None:
            return None
        ms = (time.perf_counter() - t0) * 1000.0 - load_ms
        if seen is not None:  # --explain; the reason says it all for the record
            seen["semantic_guard"] = {"step_answer": node, **other}
        reason = (
            f"two_places: {why}, but without the names it asks for {other['target']}"
            f" ({other['score']:.3f} vs {other['named_score']:.3f})"
        )
        return Resolution(instruction, None, None, ESC, None, reason, ms, None, seen or {})

    def _placed(
        self,
        instruction: str,
        node: int,
        step_no: int,
        why: str,
        t0: float,
        context: tuple[Pose | None, bool, frozenset[int]],
    ) -> Resolution | None:
        """A Step 2-4 answer of another class than the one asked, where the instruction places
        the asked class's instance in its description's words ("the plants on the south wall":
        Step 4 found the south window): that instance (`SemanticStep.placed`)."""
        step = self.semantic
        assert step is not None
        asked = step.asked_classes(instruction)
        held = self._answered_classes(node, step_no, _prepare(instruction)[1])
        if len(asked) != 1 or not asked.isdisjoint(held):
            return None
        load_ms = step.load()
        pose, _, avoid = context
        v = step.placed(instruction, asked, pose, avoid)
        if v is None or v.node_id is None:
            return None
        return self._asked_class(instruction, v, f"Step {step_no}: {why}", t0, load_ms)

    def _asked_class(
        self, instruction: str, v: Verdict, step_said: str, t0: float, load_ms: float
    ) -> Resolution:
        """The asked class's instance, in place of what a Step 2-4 answered (`step_said`)."""
        assert v.node_id is not None
        ms = (time.perf_counter() - t0) * 1000.0 - load_ms
        name = self.env.nodes[v.node_id].name
        return Resolution(instruction, v.node_id, name, SEM, SEMANTIC_STEP,
                          f"{v.reason} ({step_said})", ms, None, {}, semantic=v.info,
                          rewrites=("asked_class",), resolved_text=instruction)  # fmt: skip

    def _landmark_rest(
        self,
        instruction: str,
        node: int,
        word: str,
        why: str,
        t0: float,
        context: tuple[Pose | None, bool, frozenset[int]],
    ) -> Resolution | None:
        """What the instruction asks for once the landmark is set aside ("I just came out of
        CB202 and need the toilet" asks for a toilet), never the landmark itself; after "near",
        "next to", "by" the answer must also be the instance of its class nearest to it."""
        step = self.semantic
        assert step is not None
        pose, explain, avoid = context
        rest = step.without_landmark(instruction, node)
        if rest is None or not step.asks_something(rest):
            return None
        before_ms = (time.perf_counter() - t0) * 1000.0
        # "the red thing on the wall next to CB202's door": another object at the landmark's
        # node (the extinguisher beside the lab) is an answer; the landmark itself never is.
        sub = self.resolve(rest, pose, explain, semantic=True, avoid=avoid)
        target = (sub.semantic or {}).get("target")
        if sub.node_id == node and not (
            sub.method == SEM
            and not step.is_origin(word)
            and step.beside_at(target, node, instruction)
        ):
            return None
        if sub.node_id is None:
            return None
        if not step.is_origin(word) and not step.near_landmark(sub.node_id, node):
            return None
        # "my manufacturing class in CB204": the model, reading the rest, answers another room;
        # a room named and set aside, then another room answered by the model, is the model's
        # echo of the named one, not a reason to go elsewhere.
        if sub.method == "L3a_semantic" and target and step.echoes_room(target, node):
            return None
        reason = f"landmark {word!r} set aside ({why}); rest {rest!r}: {sub.reason}"
        return _rewritten(sub, instruction, ("landmark_set_aside", rest), reason,
                          before_ms + sub.resolve_ms)  # fmt: skip

    def _semantic_step(
        self,
        instruction: str,
        pose: Pose | None,
        reason: str,
        seen: dict[str, Any] | None,
        t0: float,
        avoid: frozenset[int],
    ) -> Resolution:
        """The step after Steps 0-6; its one-time build and load are timed apart from resolve_ms."""
        first = self._semantic is None or self._semantic.load_ms is None
        t1 = time.perf_counter()
        step = self.semantic
        assert step is not None
        room = step.one_room(instruction, self._step4_tie(instruction), pose)
        if room is not None:
            ms = (time.perf_counter() - t0) * 1000.0
            why = f"{reason}; one room: its part nearest the robot is node {room}"
            return Resolution(instruction, room, self.env.nodes[room].name, DET, 4, why, ms,
                              None, seen or {}, rewrites=("one_room",),
                              resolved_text=instruction)  # fmt: skip
        spelled = step.room_spelled_by_number(instruction)
        rule = "room_number"
        if spelled is None:
            spelled, rule = step.respelled(instruction), "respelling"
        if spelled is not None:  # "lab 202", "toylet": the cascade again, with the map's word
            before_ms = (t1 - t0) * 1000.0
            sub = self.resolve(spelled, pose, seen is not None, semantic=True, avoid=avoid)
            why = f"spelled {spelled!r}: {sub.reason}"
            return _rewritten(sub, instruction, (rule, spelled), why,
                              before_ms + sub.resolve_ms)  # fmt: skip
        lang = step.language_of(instruction)
        origins = step.without_origins(instruction) if lang in step.languages else None
        if origins is not None:  # "starting from CB202, take me to CB204": CB202 set aside
            rest, gone, kin = origins
            before_ms = (t1 - t0) * 1000.0
            sub = self.resolve(rest, pose, seen is not None, semantic=True, avoid=avoid | gone)
            if sub.node_id is not None and sub.node_id not in (kin if sub.step == 7 else gone):
                why = f"origin {_ids(sorted(gone))} set aside; rest {rest!r}: {sub.reason}"
                return _rewritten(sub, instruction, ("landmark_set_aside", rest), why,
                                  before_ms + sub.resolve_ms)  # fmt: skip
        if lang not in step.languages and lang in step.glossed:
            gloss, unknown = step.english(instruction)
            if gloss is not None:  # the English gloss through the semantic cascade
                before_ms = (t1 - t0) * 1000.0
                sub = self.resolve(gloss, pose, seen is not None, semantic=True, avoid=avoid)
                why = f"{lang} gloss {gloss!r}: {sub.reason}"
                return _rewritten(sub, instruction, ("gloss", gloss), why,
                                  before_ms + sub.resolve_ms)  # fmt: skip
            if unknown:
                ms = (time.perf_counter() - t0) * 1000.0
                lacks = ", ".join(unknown)
                why = f"{reason}; semantic_language: {lang} words the glossary lacks: {lacks}"
                return Resolution(instruction, None, None, ESC, None, why, ms, None, seen or {})
        if lang in step.languages:  # else it escalates without the model
            step.load()
        load_ms = (time.perf_counter() - t1) * 1000.0 if first else 0.0
        verdict = step.decide(instruction, pose, avoid)
        ms = (time.perf_counter() - t0) * 1000.0 - load_ms
        info = dict(verdict.info)
        if load_ms:
            info["model_load_ms"] = round(load_ms, 1)
        if info and seen is not None:
            seen["semantic"] = info
        seen = {} if seen is None else seen
        # The record's semantic_match is a scored match: an escalation before any scoring
        # ("cb205 not on the map", with only the model's load time) records none.
        scored = info if "target" in info else None
        node = verdict.node_id
        if node is None:
            return Resolution(instruction, None, None, ESC, None, f"{reason}; {verdict.reason}",
                              ms, None, seen, semantic=scored)  # fmt: skip
        name = self.env.nodes[node].name
        return Resolution(instruction, node, name, SEM, SEMANTIC_STEP, verdict.reason, ms,
                          None, seen, semantic=info)  # fmt: skip

    def _step0(
        self, tokens: frozenset[str], seen: dict[str, Any] | None, ambiguity: list[str]
    ) -> _Hit | None:
        m3 = self._m3
        found = m3.scored(tokens)
        if not found:
            return None
        if seen is not None:
            seen["step0"] = [_m3_seen(m3, s, i) for s, i in found]
        t = self.threshold
        score, i = found[0]  # best first: if it misses the threshold, every match does
        if score < t:
            return None
        best = m3.entry(i)
        if len(found) > 1:
            nodes = {m3.entry(j).node_id for s, j in found if s >= t}
            if len(nodes) > 1:
                ambiguity.append(f"ambiguous_step0: nodes {_ids(sorted(nodes))}")
                return None
            rival = next(((s, j) for s, j in found if m3.entry(j).node_id != best.node_id), None)
            if rival is not None and score - rival[0] < M3_NEAR_TIE:
                ambiguity.append(
                    f"near_tie_step0: node {best.node_id} {score:.3f}"
                    f" vs node {m3.entry(rival[1]).node_id} {rival[0]:.3f}"
                )
                return None
        match = {
            "preference_idx": best.preference_idx,
            "jaccard_score": round(score, 3),
            "matched_example": best.example,
            "frequency": best.frequency,
            "threshold": t,
        }
        why = f"Jaccard {score:.3f} with preference {best.preference_idx}"
        return best.node_id, M3, 0, why, match

    def _step6(
        self,
        cls: str,
        pose: Pose | None,
        seen: dict[str, Any] | None,
        ambiguity: list[str],
    ) -> _Hit | None:
        lab = self.labels
        if pose is None:
            ambiguity.append(f"step6_needs_pose: nearest {cls!r} asked without a robot pose")
            return None
        if seen is not None:
            ranked = lab.ranked(cls, pose.x, pose.y)
            seen["step6"] = [
                {"obj_id": p.obj_id, "node_id": p.nearest_node_id, "distance_m": d}
                for d, p in ((d, lab.poi(i)) for d, i in ranked)
            ]
        else:
            ranked = lab.nearest_two(cls, pose.x, pose.y)
        (d1, i1), (d2, i2) = ranked[0], ranked[1]
        if d2 - d1 < PROXIMITY_NEAR_TIE_M:
            ambiguity.append(
                f"near_tie_step6: {lab.poi(i1).obj_id} {d1:.2f} m"
                f" vs {lab.poi(i2).obj_id} {d2:.2f} m"
            )
            return None
        p = lab.poi(i1)
        return p.nearest_node_id, DET, 6, f"nearest {cls!r} is {p.obj_id!r} at {d1:.2f} m", None

    def nodes_named(self, scope: Sequence[str]) -> set[int]:
        """Every node a phrase names (what a negation excludes); see `exclusion`."""
        return self._exclusions.nodes_named(scope)


def wants_semantic(env: Environment, cascade: Cascade | None) -> bool:
    """Whether the semantic step runs: as `cascade` says, else as the policy's
    `tunables.semantic.enabled` (off by default: the paper cascade)."""
    return env.policy.semantic.enabled if cascade is None else cascade == "semantic"


def memory_warnings(digest: LoadedDigest, resolver: Resolver) -> tuple[str, ...]:
    """What to tell the user about memory: the digest's load warning, then dropped promotions."""
    source = "digest" if digest.path is None else str(digest.path)
    return tuple(w for w in (digest.warning, resolver.dropped_warning(source)) if w)


def _m3_seen(m3: PreferenceIndex, score: float, i: int) -> dict[str, Any]:
    e = m3.entry(i)
    return {
        "preference_idx": e.preference_idx,
        "node_id": e.node_id,
        "jaccard": round(score, 3),
        "example": e.example,
    }


def _rewritten(
    sub: Resolution,
    instruction: str,
    rewrite: tuple[str, str],
    reason: str,
    ms: float,
    **kw: Any,
) -> Resolution:
    """`sub`, the cascade's answer to the instruction rewritten by a rule (rule, text), as the
    instruction's own; an answer records the rule before any `sub` applied, and the text that
    finally answered (an escalation records none: its reason says what was tried)."""
    if sub.node_id is not None:
        rule, text = rewrite
        kw.update(rewrites=(rule, *sub.rewrites), resolved_text=sub.resolved_text or text)
    return replace(sub, instruction=instruction, reason=reason, resolve_ms=ms, **kw)


# A state said in a relative clause ("the window that doesn't close", "geamul care nu se
# închide") says which instance is meant, as the map's own descriptions do.
RELATIVE = frozenset("that which care".split())


def _ids(ids: Sequence[int]) -> str:
    return ", ".join(str(i) for i in ids)


__all__ = [
    "M3_NEAR_TIE",
    "NODE_REF",
    "PROXIMITY_NEAR_TIE_M",
    "Resolver",
    "memory_warnings",
    "node_refs",
    "wants_semantic",
]
