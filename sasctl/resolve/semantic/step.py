"""The semantic step: after Steps 0-6 fail, answer needs and paraphrases, or say why not.

The instruction is embedded once and scored (cosine, the best phrase of each target) against
every target of `affordances`: classes, attribute groups, single POIs, the digest's promoted
examples (semantic Step 0) and the places the building lacks (`not_here`). It answers only when

- no aversion cue ("the last place I want…", "I hate…") is present: embeddings do not see
  negation, and marked negations never get here (the cascade escalates them first);
- no room number or code the map does not list is named ("room CB205"): never answer for a
  place the map lacks with the nearest thing it has;
- the best target is a place of this map (not `not_here`), scores at least `threshold`, and
  beats the best target sharing none of its nodes by `margin`.

A target with several nodes (a class, "seating") is narrowed to one POI when one of its POIs
stands out by `POI_MARGIN`, else to the instance nearest the robot, as Step 6 does.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import replace
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sasctl.digest.load import PromotionEntry
from sasctl.env import Environment, Pose, SemanticTunables, euclidean
from sasctl.resolve.labels import PROXIMITY, class_aliases
from sasctl.resolve.semantic.affordances import (
    Vocabulary,
    load_vocabulary,
    naming,
    poi_documents,
    vocabulary_path,
)
from sasctl.resolve.semantic.clauses import FILLER, asks_for_place, clauses, goal_clause
from sasctl.resolve.semantic.geometry import anchor, near_landmark, nearest_clear
from sasctl.resolve.semantic.landmarks import (
    is_origin,
    landmark,
    without_landmark,
    without_origins,
)
from sasctl.resolve.semantic.mapwords import (
    distinct_cues,
    instance_cues,
    label_words,
    mention_index,
    node_words,
)
from sasctl.resolve.semantic.placement import place, where_words
from sasctl.resolve.semantic.rooms import definite, numbered_classes
from sasctl.resolve.semantic.spelling import respelled, room_spelled_by_number
from sasctl.resolve.semantic.targets import Target, Verdict, targets
from sasctl.resolve.semantic.words import (
    BACK,
    COMPASS,
    CONTROL,
    DIRECTIONS,
    GLOSSED_LANGUAGES,
    LANDMARK,
    LANDMARK_PAIRS,
    MODEL_LANGUAGES,
    NEAR,
    NEAR_PAIRS,
    NEEDS,
    NOT_QUALIFIERS,
    OF,
    OTHER,
    PART_ROLES,
    PART_WORDS,
    POSSESSIVE_AFTER,
    POSSESSIVE_BEFORE,
    PROXIMITY_WORDS,
    REQUEST,
    REQUEST_WORDS,
    RO_PREPOSITIONS,
    SCOPE,
    THEM,
    WHERE,
    WITH,
    after_landmark,
    aversion,
    language,
    polarity_clash,
    room_codes,
    says_temperature,
)
from sasctl.text import STOPWORDS, normalize

if TYPE_CHECKING:
    from sasctl.resolve.semantic.encoder import Encoder, Vectors

# Within a class, one POI's own description must beat its siblings' by this much to be chosen
# over the nearest instance ("the lab next to the toilets" is lab_cb204, not the nearest lab).
POI_MARGIN = 0.08
PROXIMITY_NEAR_TIE_M = 0.05  # as Step 6
# "a seat by the window": beside means within arm's reach of a seat, about a metre (the chair
# is 0.4 m from the north window, the radiator 2.4 m from the south one).
BESIDE_M = 1.0
TOP_K = 5  # candidates kept for --explain and the record
# A digest example is one sentence someone once said, not a class's many phrases, so a vague
# question ("where do people usually take a break around here?") lands near it by its generic
# words: it must beat the runner-up by this much more than the margin. On the six development
# sets the example answers that were right had margins 0.149-0.222, the one wrong 0.120.
EXAMPLE_EXTRA_MARGIN = 0.04
VECTOR_CACHE = 4096  # embedded texts kept per step
# The rest of an instruction without the place it names must ask for another place as strongly
# as the step needs to answer (its `threshold`), and beat the named place on that rest by this,
# to count as a second one. (Round 3's floor of 0.45 read "the window on the north side" without
# "window", "on the side", as a request for a seat.)
MASKED_MARGIN = 0.1


# What a numbered room is called around its number ("room 204", "sala 204").
_ROOM_NOUNS = frozenset("room rooms number nr sala sal camera".split())
# A singular demonstrative names what it points at when a place follows ("that black chair").
_SINGULAR_BACK = frozenset({"that", "this"})
# What ends a statement that something is over ("the lecture's over"), asking for nothing.
_OVER = frozenset("over ended finished".split())
# Words putting requests in order: a class named beside the goal clause is asked for too.
_SEQUENCE = frozenset("first then afterwards next apoi intai".split())
# Words that open or soften a question and ask for nothing ("but where's ...", "um").
_ECHO_FILLERS = frozenset(
    "but so and um uh ok okay well hi hello excuse sorry here there r u needs".split()
)
# What English contractions leave once folded ("i m", "don t", "we ll", "you re").
_PIECES = frozenset("i m s t ll ve re d".split())
# Prepositions that, the place after them masked, ask for nothing ("leave through the ...").
_BARE_PREPOSITIONS = frozenset("through via into onto toward towards across along prin".split())
# Words of a goal clause that only say when ("show me where that is now").
_WHEN = frozenset("now then soon first later acum apoi".split())


def _core(focus: str) -> str:
    """What the step scores of its focus: without how a request starts, nor where the speaker
    already is ("is there a way out on this floor?")."""
    return REQUEST.sub("", " ".join(SCOPE.sub(" ", focus).split())) or focus


class Deferred(Exception):
    """`embed` inside `SemanticStep.deferring` met texts not embedded yet (they are recorded)."""

    def __init__(self, texts: list[str]) -> None:
        super().__init__(f"{len(texts)} text(s) to embed")
        self.texts = texts


class SemanticStep:
    """The step over one map and digest; the model and vectors load on the first `decide`."""

    def __init__(
        self,
        env: Environment,
        promotions: Sequence[tuple[int, PromotionEntry]],
        tunables: SemanticTunables | None = None,
        vocabulary: Vocabulary | None = None,
        encoder: Encoder | None = None,
    ) -> None:
        self.env = env
        self.tunables = env.policy.semantic if tunables is None else tunables
        self.vocabulary = (
            load_vocabulary(vocabulary_path(env)) if vocabulary is None else vocabulary
        )
        self.targets = targets(env, self.vocabulary, promotions)
        # Words the map itself uses: a code among them ("cb203", ambiguous at Step 4) is known.
        self._known_words = (
            label_words(env)
            | frozenset(w for t in self.targets for p in t.phrases for w in normalize(p).split())
            | frozenset(
                w
                for ps in self.vocabulary.values.values()
                for p in ps
                for w in normalize(p).split()
            )
            | frozenset(w for k in PROXIMITY for w in k.split())
        )
        self._mentions = mention_index(env)
        self._numbered = numbered_classes(env)
        self._where = [where_words(p) for p in env.pois]
        at: dict[str, set[int]] = {}
        for p in env.pois:
            at.setdefault(p.class_name, set()).add(p.nearest_node_id)
        # Classes at one node (the chair, the radiator): a landmark that is one place.
        self._single = {c: next(iter(ns)) for c, ns in at.items() if len(ns) == 1}
        # The words naming each class ("plant", "pot"): "plants" after one is a plural.
        self._class_heads = {
            c: frozenset(w for a in (c, *class_aliases(c)) for w in normalize(a).split())
            for c in {p.class_name for p in env.pois}
        }
        # Words a misspelt one may be meant as: the map's and its vocabulary's (`respelled`).
        self._spelling = sorted(w for w in self._known_words if len(w) >= 4 and w.isalpha())
        self._node_words = node_words(env)
        # ("m" of toilet_m is no name: "i m" names nothing.)
        self._place_words = frozenset(
            w for ws in self._node_words.values() for w in ws if len(w) > 1 and not w.isdigit()
        )
        self._cues = instance_cues(env, self.vocabulary)
        # POI index -> its documents in lower case (where it is, for `direction_clash`).
        self._poi_text = [tuple(d.casefold() for d in poi_documents(p)) for p in env.pois]
        # Node -> the words naming one instance apart from the rest of its class ("gents").
        self._distinct = distinct_cues(env, self._cues)
        self._rooms = {
            i: naming(p.attributes["room_number"])
            for i, p in enumerate(env.pois)
            if isinstance(p.attributes.get("room_number"), str)
        }
        self.languages = MODEL_LANGUAGES
        self.glossed = GLOSSED_LANGUAGES
        self._encoder = encoder
        # Text -> vector of what the step embedded (instructions and their masked rests), so a
        # repeated instruction, or one `prefetch` embedded in a batch, is not embedded again.
        self._vectors: dict[str, Any] = {}
        self._matrix: Vectors | None = None
        self._owner: Any = None
        self._starts: Any = None
        self.load_ms: float | None = None
        self._deferred: list[str] | None = None  # see `deferring`

    @property
    def model_id(self) -> str:
        """The model's id as recorded (without loading it)."""
        from sasctl.resolve.semantic.encoder import MODEL_ID

        return MODEL_ID if self._encoder is None else self._encoder.model_id

    def describe(self) -> dict[str, Any]:
        """The configuration a startup record carries (without loading the model)."""
        t = self.tunables
        return {
            "model_id": self.model_id,
            "affordances_md5": self.vocabulary.md5,
            "affordances_path": None if self.vocabulary.path is None else str(self.vocabulary.path),
            "threshold": t.threshold,
            "margin": t.margin,
            "targets": len(self.targets),
        }

    def load(self, use_store: bool = True) -> float:
        """Load the model and the target vectors now (ms); later calls cost nothing."""
        if self._matrix is not None:
            return 0.0
        t0 = time.perf_counter()
        import numpy as np

        from sasctl.resolve.semantic.store import embed, read_store, store_path

        if self._encoder is None:
            from sasctl.resolve.semantic.encoder import shared_encoder

            self._encoder = shared_encoder()
        known: dict[str, Any] = {}
        if use_store and self.vocabulary.path is not None:
            known = read_store(store_path(self.vocabulary.path), self._encoder.model_id)
        phrases = [p for t in self.targets for p in t.phrases]
        self._matrix = embed(self._encoder, phrases, known)
        sizes = [len(t.phrases) for t in self.targets]
        self._starts = np.cumsum([0, *sizes[:-1]])
        self.load_ms = (time.perf_counter() - t0) * 1000.0
        return self.load_ms

    def embed(self, texts: Sequence[str]) -> None:
        """Embed the texts not embedded yet, in batches (one model call per `BATCH` texts)."""
        from sasctl.resolve.semantic.store import BATCH

        self.load()
        assert self._encoder is not None
        missing = [t for t in dict.fromkeys(texts) if t not in self._vectors]
        if missing and self._deferred is not None:
            self._deferred.extend(missing)
            raise Deferred(missing)
        if len(self._vectors) + len(missing) > VECTOR_CACHE:
            self._vectors.clear()  # a long-running navigator: keep memory bounded
        for i in range(0, len(missing), BATCH):
            chunk = missing[i : i + BATCH]
            self._vectors.update(zip(chunk, self._encoder.encode(chunk), strict=True))

    @contextmanager
    def deferring(self, missed: list[str]) -> Iterator[None]:
        """Within it, `embed` of a text not embedded yet adds it to `missed` and raises
        `Deferred` instead of calling the model: a batch (`Resolver.resolve_all`) learns what
        the rewritten texts of its lines need (a goal clause, a gloss, a negation's rest) and
        embeds them together, instead of one model call per line."""
        self._deferred = missed
        try:
            yield
        finally:
            self._deferred = None

    def clear_cache(self) -> None:
        """Forget embedded instructions (the benchmark times each one afresh)."""
        self._vectors.clear()

    def english(self, instruction: str) -> tuple[str | None, tuple[str, ...]]:
        """The English gloss of a Romanian instruction (None: a word is unknown; those words),
        or the instruction itself when it is in a language the model reads."""
        from sasctl.resolve.semantic.glossary import glossary_ro

        lang = self.language_of(instruction)
        if lang in self.languages:
            return instruction, ()
        if lang not in self.glossed:
            return None, ()
        gloss, unknown = glossary_ro().gloss(instruction, self._gloss_known)
        if gloss is not None and self.language_of(gloss) not in self.languages:
            return None, ()  # still reads as Romanian: never glossed twice
        return gloss, unknown

    @cached_property
    def _gloss_known(self) -> frozenset[str]:
        """Words a gloss passes through as they are: the map's and English ones. Built once:
        the union of ~20k words costs 2 ms, which per Romanian line (twice in a batch: `texts`,
        then the cascade) was a fifth of what batching saves."""
        from sasctl.resolve.semantic.glossary import english_words

        return self._known_words | english_words()

    def language_of(self, text: str) -> str:
        """`language`, and Romanian too when most of its words are Romanian words of the
        glossary rather than English ones ("miroase a fum" has no Romanian function word)."""
        lang = language(text)
        if lang != "en" or "ro" not in self.glossed:
            return lang
        from sasctl.resolve.semantic.glossary import english_words, glossary_ro

        english, known = english_words(), glossary_ro()
        words = normalize(text).split()
        # "I'm", "it's" fold to "i m", "it s": the pieces are English, whatever the glossary has.
        ro = sum(1 for w in words if w not in english and w not in _PIECES and known.knows(w))
        en = sum(1 for w in words if w in english)
        return "ro" if ro > en else lang

    def texts(self, instruction: str) -> list[str]:
        """What `decide` embeds for an instruction: its core, and the rest without the places
        it names (the second-place check), so both go to the model in one call."""
        if self.language_of(instruction) not in self.languages:
            gloss = self.english(instruction)[0]
            return [] if gloss is None else self._texts(gloss)
        return self._texts(instruction)

    def _texts(self, instruction: str) -> list[str]:
        norm = self.focus(instruction)
        core = _core(norm)
        rest = self._rest(norm.split())
        return [core] if rest is None else [core, rest]

    def goal(self, instruction: str) -> tuple[str, ...] | None:
        """`goal_clause`, knowing which words name a place of this map."""
        return goal_clause(instruction, self._names_place)

    def part_of_room(self, rest: str, negated: Sequence[Sequence[str]]) -> str | None:
        """A negation's rest asking only for a part of a room ("not the entrance of CB203, the
        exit side"), as that part of the one room the negated phrases name ("the exit side
        cb203"): the rest names no place but by part words. Else None (the model read "the
        exit side" as the hall's emergency exit)."""
        words = normalize(rest).split()
        if PART_WORDS.isdisjoint(words) or self._names_place(
            [w for w in words if w not in PART_WORDS]
        ):
            return None
        said = {w for scope in negated for w in scope}  # each negated phrase's (normal) words
        rooms = {r for r in self._rooms.values() if r in said}
        if len(rooms) != 1:
            return None
        (room,) = rooms
        # By its role, the part is named by its id: "exit" also names the emergency_exit class,
        # which the class-conflict guard would otherwise answer.
        part = self._part_by_role(words, [i for i, r in self._rooms.items() if r == room])
        return self.env.pois[part].obj_id if part is not None else f"{rest} {room}"

    def part_named(self, words: Sequence[str]) -> int | None:
        """The node of the part of one room that `words` name by its role ("the exit of
        CB203": CB203's exit side; "exit" alone names the hall's emergency exits), or None."""
        said = set(normalize(" ".join(words)).split())
        rooms = {r for r in self._rooms.values() if r in said}
        if len(rooms) != 1:
            return None
        (room,) = rooms
        part = self._part_by_role(list(said), [i for i, r in self._rooms.items() if r == room])
        return None if part is None else self.env.pois[part].nearest_node_id

    def echoes_room(self, key: str, node: int) -> bool:
        """Whether the target `key` is of the class of a room at `node` (a lab, for CB204's
        lab): the model's answer then echoes the room named, not what else is asked."""
        pois = self.env.pois
        kinds = {pois[i].class_name for i in self._rooms if pois[i].nearest_node_id == node}
        target = next((t for t in self.targets if t.key == key), None)
        return target is not None and any(pois[i].class_name in kinds for i in target.pois)

    def names_place(self, words: Sequence[str]) -> bool:
        """Whether words name a place of this map (a class or a node's or POI's name)."""
        return self._names_place(words)

    def _names_place(self, words: Sequence[str]) -> bool:
        return bool(self._mentions.find(list(words))) or any(w in self._place_words for w in words)

    def focus(self, instruction: str) -> str:
        """The normalised text the step scores: the goal clause when the instruction names a
        place outside it ("next to the plants it's too cold, take me somewhere warm" is about
        "take me somewhere warm"), else the whole instruction."""
        norm = normalize(instruction)
        goal = self.goal(instruction)
        if goal is None:
            return norm
        rest = [c for c in clauses(instruction) if c.words != goal]
        # A class or a room named outside it ("I'm delivering a box to CB203 but I need the
        # toilet first"): the other clause is an aside.
        outside = len(self._mentions.find(norm.split())) > len(
            self._mentions.find(list(goal))
        ) or any(self._names_place(c.words) for c in rest)
        # The rest only says when ("…before my presentation"): it is not what is asked for.
        background = bool(rest) and all(c.background for c in rest)
        # "…, so show me where that is now": a goal clause that asks nothing of its own points
        # back to the rest, which is then what the step reads.
        said = set(goal) - STOPWORDS - NEEDS - REQUEST_WORDS - FILLER - BACK - _WHEN
        narrow = (outside or background) and bool(said)
        return " ".join(goal) if narrow else norm

    def prefetch(self, instructions: Sequence[str]) -> None:
        """Embed everything `decide` will need for these instructions, batched."""
        self.embed([t for i in instructions for t in self.texts(i)])

    def scores(self, text: str) -> list[tuple[float, int]]:
        """(score, target index) best first: the best phrase of each target."""
        import numpy as np

        self.embed([text])
        assert self._matrix is not None
        sims = self._matrix @ self._vectors[text]
        best = np.maximum.reduceat(sims, self._starts)
        order = np.argsort(-best, kind="stable")
        # tolist: the same Python floats and ints as float()/int() per element, in one call.
        return list(zip(best[order].tolist(), order.tolist(), strict=True))

    def _best_phrase(self, text: str, target: int) -> str:
        assert self._matrix is not None
        start = int(self._starts[target])
        rows = self._matrix[start : start + len(self.targets[target].phrases)]
        return self.targets[target].phrases[int((rows @ self._vectors[text]).argmax())]

    def decide(
        self, instruction: str, pose: Pose | None, avoid: frozenset[int] = frozenset()
    ) -> Verdict:
        """Answer or escalate one instruction that Steps 0-6 could not resolve; never with a
        node of `avoid` (what a negation excluded: a class answer picks among the others)."""
        norm = normalize(instruction)
        words = norm.split()
        lang = self.language_of(instruction)
        if lang not in self.languages:
            return Verdict(None, f"semantic_language: {lang} stays on Steps 0-6", {})
        cue = aversion(norm)
        if cue:
            return Verdict(None, f"semantic_aversion: {cue!r}", {})
        if CONTROL.match(norm):
            return Verdict(None, "semantic_control: a command to the robot, not a place", {})
        codes = [w for w in room_codes(words) if w not in self._known_words]
        if codes:
            return Verdict(None, f"unknown_place: {', '.join(codes)} not on the map", {})
        qualifier = self._unknown_qualifier(words)
        if qualifier:
            return Verdict(None, f"unknown_place: no {qualifier!r} on the map", {})
        mine = self.possessive(words)
        if mine:
            return Verdict(None, f"vague_possessive: {mine!r} is not one place of the map", {})
        parts = clauses(instruction)
        if parts and all(c.background for c in parts) and parts[-1].words[-1] in _OVER:
            # "the lecture's over": what is over or put off, and nothing asked beside it.
            return Verdict(None, "semantic_background: it says what is over, asks for nothing", {})
        self.embed(self.texts(instruction))
        focus = self.focus(instruction)
        # "the lab at the eastern end of the corridor": the class it names, placed by the
        # words of its instances' descriptions, before the model reads "end of the corridor".
        asked = self.asked_classes(focus)
        placed = self.placed(focus, asked, pose, avoid)
        if placed is not None:
            return placed
        # "the plant next to the black chair": the asked class's instance nearest the one
        # instance named after "next to", "by"..., if one is clearly nearest.
        beside = self._beside(focus.split(), asked)
        if beside is not None:
            near = self.within_class(focus, asked, beside, avoid)
            if near is not None:
                return near
        near_mark = self._beside_class(focus.split(), asked, avoid)
        if near_mark is not None:
            return near_mark
        core = _core(focus)
        # A target matched by a phrase stating the opposite ("this corridor is freezing" by
        # "it is hot in this corridor") is the model's confusion, not a candidate.
        ranked = self.scores(core)
        temperature = says_temperature(core)
        if temperature:
            ranked = [r for r in ranked if not polarity_clash(core, self._best_phrase(core, r[1]))]
        tun = self.tunables
        s1, i1 = ranked[0]
        best = self.targets[i1]
        # "where are the toilets?" scored next as CB204's lab, whose description says it is
        # "near the toilets": a POI of a class the instruction does not name, rivalling the
        # class it does name, is that class's landmark, not another answer.
        echo = self._landmark_echo(best, focus.split())
        rival = next(
            ((s, i) for s, i in ranked[1:]
             if self._rivals(best, self.targets[i]) and not echo(self.targets[i])),
            None,
        )  # fmt: skip
        s2 = rival[0] if rival else 0.0
        info = self._match(core, i1, s1, rival, tun.margin)
        info["top"] = [
            {"target": self.targets[i].key, "score": round(s, 4),
             "nodes": sorted(self.targets[i].nodes)}
            for s, i in ranked[:TOP_K]
        ]  # fmt: skip
        if not best.nodes:
            return Verdict(None, f"not_on_map: best match {info['phrase']!r} is not here", info)

        if s1 < tun.threshold:
            return Verdict(None, f"semantic_low: {best.key} {s1:.3f} < {tun.threshold}", info)
        # "brr, my teeth are chattering" scored as the restroom, "like an oven" as the radiator:
        # a bare heat or cold state matched by a phrase about neither is the model's guess at
        # the sentence's other words, so it must clear threshold + margin (as a negation's rest
        # stating the speaker's state must). A request beside the state ("too hot, take me
        # somewhere I can get some fresh air") says what is wanted, and is read as it is.
        strict = tun.threshold + tun.margin
        if (
            temperature
            and s1 < strict
            and not says_temperature(info["phrase"])
            and not asks_for_place(core)
        ):
            why = f"semantic_temperature: {best.key} {s1:.3f} < {strict:.2f} by {info['phrase']!r}"
            return Verdict(None, why, info)
        if s1 - s2 < tun.margin and rival is not None:
            # A rival of the same kind ("the chair" vs the radiator, both seats; the men's vs the
            # women's restroom) does not make the need ambiguous: the margin is then taken over
            # the best target outside the smallest class or attribute group holding both.
            group = self._group(best.nodes | self.targets[rival[1]].nodes)
            outside = None
            if group is not None:
                outside = next(
                    ((s, i) for s, i in ranked[1:] if self._rivals(group, self.targets[i])), None
                )
            s3 = outside[0] if outside else 0.0
            named = self.named_nodes(instruction, group.key) if group is not None else set()
            if group is None or s1 - s3 < tun.margin or (named and named != set(best.nodes)):
                why = f"semantic_margin: {best.key} {s1:.3f} vs {info['runner_up']} {s2:.3f}"
                return Verdict(None, why, info)
            info.update(
                group=group.key,
                sibling=info["runner_up"],
                sibling_score=info["runner_up_score"],
                runner_up=None if outside is None else self.targets[outside[1]].key,
                runner_up_score=round(s3, 4),
                margin=round(s1 - s3, 4),
            )
        needed = tun.margin + EXAMPLE_EXTRA_MARGIN
        if best.key.startswith("example:") and rival is not None and info["margin"] < needed:
            why = f"example_margin: {best.key} margin {info['margin']:.3f} < {needed:.2f}"
            return Verdict(None, why, info)
        other = self._second_place(focus.split(), best)
        if other is not None:
            info["masked"] = other
            why = (
                f"two_places: it names {other['named']}, and without it asks for {other['target']}"
            )
            return Verdict(None, why, info)
        asked = self.asked_classes(focus)
        if asked and best.pois and not any(self.env.pois[i].class_name in asked for i in best.pois):
            # "the plant near the black chair" scored as the chair: not the class it asks for,
            # but where it is: the instance of the asked class nearest to it, if one is clear.
            (at,) = best.nodes if len(best.nodes) == 1 else (None,)
            if at is not None and self.placed_by(focus, at):
                near = self.within_class(focus, asked, at, avoid)
                if near is not None:
                    return near
            why = f"semantic_class: {best.key} is not a {', '.join(sorted(asked))}"
            return Verdict(None, why, info)
        if avoid & best.nodes:
            pois = tuple(i for i in best.pois if self.env.pois[i].nearest_node_id not in avoid)
            if not pois or not best.pois:
                return Verdict(None, f"semantic_negated: {best.key} is what it excludes", info)
            nodes = frozenset(self.env.pois[i].nearest_node_id for i in pois)
            best = replace(best, nodes=nodes, pois=pois)
            info["excluded"] = sorted(avoid)
        verdict = self._choose(best, ranked, pose, info, focus.split(), words)
        clash = (
            None
            if verdict.node_id is None
            else self.direction_clash(words, verdict.node_id, self.asked_classes(focus))
        )
        if clash is not None:
            return Verdict(None, f"semantic_direction: {clash}", info)
        room = None if verdict.node_id is None else self.room_clash(instruction, verdict.node_id)
        if room is not None:
            return Verdict(None, f"semantic_room: {room}", info)
        return verdict

    def room_clash(self, instruction: str, node: int) -> str | None:
        """A room the instruction places a one-instance class in or by that the instance is not
        at nor described by ("the red canister on the wall in CB203": the extinguisher is at
        CB202): where the speaker saw it is not where it is, so which object is meant is a
        guess. A room named outside the goal clause is an aside ("there's smoke coming out of
        CB203, where's the extinguisher?")."""
        goal = self.goal(instruction)
        said = set(normalize(instruction).split() if goal is None else goal)
        named = {r for r in self._rooms.values() if r in said}
        pois = self.env.pois
        for i, poi in enumerate(pois):
            if poi.nearest_node_id != node or poi.class_name not in self._single:
                continue
            here = {r for j, r in self._rooms.items() if pois[j].nearest_node_id == node}
            away = named - here - self._where[i]
            if away:
                return f"{poi.obj_id} is not in or by {', '.join(sorted(away))}"
        return None

    def direction_clash(
        self, words: Sequence[str], node: int, classes: frozenset[str] = frozenset()
    ) -> str | None:
        """A compass direction the instruction gives that no POI at `node` has ("the lab at the
        far west end" scored as CB203's "Eastern end": the model does not tell east from west).
        With the `classes` asked, only their POIs there count: "the window on the western side"
        is not the south window because plant_3 beside it is "westernmost of east cluster"."""
        asked = {r for w in words for r in COMPASS if w.startswith(r) or w in COMPASS[r]}
        if not asked:
            return None
        here = [i for i, p in enumerate(self.env.pois) if p.nearest_node_id == node]
        own = [i for i in here if self.env.pois[i].class_name in classes]
        texts = [" ".join(self._poi_text[i]) for i in own or here]
        if any(all(r in t for r in asked) for t in texts):
            return None
        return f"{', '.join(sorted(asked))} is not where node {node} is"

    def english_words_of(self, words: Sequence[str]) -> list[str]:
        """Words as the English labels name them: a Romanian phrase's gloss ("toaleta
        barbatilor" -> "toilet men", so the label `type: men` narrows it), else the words."""
        text = " ".join(words)
        if self.language_of(text) in self.languages:
            return list(words)
        gloss = self.english(text)[0]
        return list(words) if gloss is None else normalize(gloss).split()

    def asks_something(self, text: str) -> bool:
        """Whether a text holds a word beyond requests and stop words ("take me to" does not)."""
        words = set(normalize(text).split())
        return bool(words - STOPWORDS - NEEDS - REQUEST_WORDS)

    def vague_exclusion(self, words: Sequence[str]) -> bool:
        """Whether negated words exclude an area or point back, not a place: "near the windows",
        "lângă calorifer", "the ones on the south side" (which ones: said elsewhere)."""
        ws = [w for w in normalize(" ".join(words)).split() if w not in ("the", "a", "an")]
        # "that black chair" names what "that" points at; "the ones on the south side" does not
        # (which ones is said only when `areas.excluded_by_area` reads the area, before this).
        back = BACK.intersection(ws)
        if back and not (back <= _SINGULAR_BACK and self._names_place(ws)):
            return True
        if any(w in LANDMARK for w in ws):
            return True
        return any(p in LANDMARK_PAIRS for p in itertools.pairwise(ws))

    def negated_nodes(self, scopes: Sequence[Sequence[str]]) -> frozenset[int]:
        """The nodes of what each negated phrase means, as the model reads it ("fresh air" in
        "no fresh air for me" is the window that opens), when it clears the threshold: a
        negation excludes what it means, not only the places it names."""
        out: set[int] = set()
        texts = []
        for scope in scopes:
            text = " ".join(scope)
            if self.language_of(text) not in self.languages:
                text = self.english(text)[0] or ""
            words = frozenset(normalize(f"{' '.join(scope)} {text}").split())
            # "not the gents": the instance it names apart from its siblings, not the class.
            cued = {n for n, cues in self._distinct.items() if cues & words}
            out |= cued
            if not cued and self.asks_something(text):
                texts.append(REQUEST.sub("", normalize(text)))
        if not texts:
            return frozenset(out)
        self.embed(texts)
        for text in texts:
            s, i = self.scores(text)[0]
            if s >= self.tunables.threshold:
                out.update(self.targets[i].nodes)
        return frozenset(out)

    def cued_class(self, rest: str, avoid: frozenset[int]) -> str | None:
        """The class a negation excluded an instance of, when what it leaves names no class but
        one other instance by its value ("not the women's toilet, I'm a man": `type: men`);
        else None."""
        words = set(self.english_words_of(normalize(rest).split()))
        if self._mentions.find(sorted(words)) or not avoid:
            return None
        pois = self.env.pois
        hit = {
            p.class_name
            for i, p in enumerate(pois)
            if p.nearest_node_id not in avoid
            and any(q.class_name == p.class_name and q.nearest_node_id in avoid for q in pois)
            and self._cues.get(i, frozenset()) & words
        }
        return next(iter(hit)) if len(hit) == 1 else None

    def absent(self, words: Sequence[str]) -> bool:
        """Whether negated words mean a place this building lacks ("forget the library"): they
        exclude nothing, which is known."""
        text = " ".join(words)
        if self.language_of(text) not in self.languages:
            text = self.english(text)[0] or ""
        core = REQUEST.sub("", normalize(text))
        if not core or not self.asks_something(core):
            return False
        s, i = self.scores(core)[0]
        return not self.targets[i].nodes and s >= self.tunables.threshold

    def _group(self, nodes: frozenset[int]) -> Target | None:
        """The smallest class or attribute target holding all of `nodes`, if any."""
        groups = [
            t for t in self.targets if t.key.startswith(("class:", "attr:")) and nodes <= t.nodes
        ]
        return min(groups, key=lambda t: (len(t.nodes), t.key), default=None)

    def _rivals(self, best: Target, other: Target) -> bool:
        """Whether `other` is another answer than `best`: it shares none of its nodes and is not
        a part of the same room (CB203's entrance and exit side are one lab)."""
        if not other.nodes.isdisjoint(best.nodes):
            return False
        rooms = {self._rooms.get(i) for i in (*best.pois, *other.pois)}
        return not (best.pois and other.pois and len(rooms) == 1 and None not in rooms)

    def _landmark_echo(self, best: Target, words: Sequence[str]) -> Callable[[Target], bool]:
        """A test of rivals: whether one is a single POI the instruction does not name (by class
        or by its node's words) while it names `best`'s class ("toilets"), so the POI scores
        only by the words its own description says of that class ("near the toilets")."""
        found = self._mentions.find(list(words))
        named = {c for _, _, cs in found for c in cs}
        kinds = {self.env.pois[i].class_name for i in best.pois}
        said = set(words)
        # Only the class and words of asking: "where's the plant shop?", "the toilet on the
        # second floor" say something more (a place the map may lack), so the rival stands.
        heads = {w for a, b, _ in found for w in words[a:b]}
        if said - heads - STOPWORDS - NEEDS - REQUEST_WORDS - FILLER - _ECHO_FILLERS:
            return lambda other: False
        # Only the class is named: no other class, no other node's name, no "room".
        elsewhere = any(
            not said.isdisjoint(ws) for n, ws in self._node_words.items() if n not in best.nodes
        )
        if not best.key.startswith("class:") or named != kinds or elsewhere or _ROOM_NOUNS & said:
            return lambda other: False

        def echo(other: Target) -> bool:
            if not other.key.startswith("poi:") or len(other.pois) != 1:
                return False
            return said.isdisjoint(self._class_heads[self.env.pois[other.pois[0]].class_name])

        return echo

    def _unknown_qualifier(self, words: list[str]) -> str | None:
        """A class named with a qualifier the map never uses: "the chemistry lab"."""
        for a, b, _ in self._mentions.find(words):
            before = [w for w in words[:a] if len(w) > 1]
            if before and before[-1] not in NOT_QUALIFIERS and before[-1] not in self._known_words:
                return f"{before[-1]} {' '.join(words[a:b])}"
            tail = words[b : b + 5]
            if tail and tail[0] in WITH:
                odd = [
                    w for w in tail[1:]
                    if w not in NOT_QUALIFIERS and w not in self._known_words and len(w) > 2
                ]  # fmt: skip
                if odd:
                    return f"{' '.join(words[a:b])} {tail[0]} {odd[0]}"
            # "the toilet in the dorm": a place the map has no word for (round 6: the int8
            # graph's margin alone no longer escalated it)
            inside = [w for w in words[b + 1 : b + 3] if w not in ("the", "a")][:1]
            if (
                words[b : b + 1] == ["in"]
                and inside
                and len(inside[0]) > 2
                and inside[0] not in NOT_QUALIFIERS | DIRECTIONS
                and inside[0] not in self._known_words
            ):
                return f"{' '.join(words[a:b])} in {inside[0]}"
            after = words[b : b + 2]
            if (
                len(after) == 2
                and after[0] in OF
                and after[1] not in RO_PREPOSITIONS | DIRECTIONS
                and after[1] not in self._known_words
            ):
                return " ".join(words[a : b + 2])
        return None

    def possessive(self, words: Sequence[str]) -> str | None:
        """A class named with a possessive ("my lab", "biroul meu"), if any."""
        ws = list(words)
        for a, b, _ in self._mentions.find(ws):
            if a > 0 and ws[a - 1] in POSSESSIVE_BEFORE:
                return " ".join(ws[a - 1 : b])
            if b < len(ws) and ws[b] in POSSESSIVE_AFTER:
                return " ".join(ws[a : b + 1])
        return None

    def one_room(self, instruction: str, tied: Sequence[int], pose: Pose | None) -> int | None:
        """The node of the part of one room nearest the robot, when Step 4 tied between POIs
        that are all that one room (CB203's entrance and exit side) and the instruction says
        nothing else about it ("where is lab CB203", not "the back door of CB203")."""
        rooms = {self._rooms.get(i) for i in tied}
        if len(tied) < 2 or len(rooms) != 1 or pose is None:
            return None
        (room,) = rooms
        if room is None:
            return None
        named = {
            w for i in tied for w in self._node_words.get(self.env.pois[i].nearest_node_id, ())
        }
        named |= {w for i in tied for w in self._cues.get(i, ())} | set(room.split())
        goal = self.goal(instruction)
        if goal is None and len(clauses(instruction)) > 1:
            return None  # no clause to go by: the room may be an aside
        words = list(goal) if goal is not None else normalize(instruction).split()
        if named.isdisjoint(words):
            return None  # the room is named outside the request ("after the seminar in CB203")
        role = self._part_by_role(words, tied)
        if role is not None:
            return self.env.pois[role].nearest_node_id
        # "I just came out of CB203 and I'm frozen": the room is where the speaker was, not
        # where they go, so which of its parts is nearest says nothing.
        if any(is_origin(w) for w in self._words_before(words, named)):
            return None
        left = set(words) - named - STOPWORDS - NEEDS - REQUEST_WORDS
        # Words about which part ("the back door of CB203") or another place named in the
        # request decide between the parts; anything else ("a delivery for CB203") does not.
        own = {self.env.pois[i].class_name for i in tied}
        other = {c for _, _, cs in self._mentions.find(words) for c in cs} - own
        if left & PART_WORDS or other:
            return None
        pois = self.env.pois
        dist = sorted((euclidean(pose.x, pose.y, pois[i].x, pois[i].y), i) for i in tied)
        if dist[1][0] - dist[0][0] < PROXIMITY_NEAR_TIE_M:
            return None
        return pois[dist[0][1]].nearest_node_id

    def _part_by_role(self, words: Sequence[str], tied: Sequence[int]) -> int | None:
        """The POI (index) of the one part of `tied` whose id says the role the words ask of
        the room ("pe unde se iese din sala CB203", "the exit of CB203": its exit side, not the
        part nearest the robot); None when no role or not exactly one part has it."""
        for role, asked in PART_ROLES.items():
            if asked.isdisjoint(words):
                continue
            parts = [i for i in tied if role in self.env.pois[i].obj_id.split("_")]
            if len(parts) == 1:
                return parts[0]
        return None

    @staticmethod
    def _words_before(words: Sequence[str], named: set[str]) -> list[str]:
        """The (up to two) words before the first word of `named`, as one- and two-word
        phrases, so "out of" is read as `ORIGIN` has it."""
        k = next((k for k, w in enumerate(words) if w in named), 0)
        before = [w for w in words[max(0, k - 3) : k] if w not in ("the", "a", "an")][-2:]
        return [*before, " ".join(before)] if len(before) == 2 else before

    def respelled(self, instruction: str) -> str | None:
        """`spelling.respelled` against this map's words, for an instruction in a language the
        model reads and with no aversion cue (the step escalates those: a respelt name must not
        slip past to Step 2); else None."""
        if self.language_of(instruction) not in self.languages:
            return None
        if aversion(normalize(instruction)):
            return None
        return respelled(normalize(instruction).split(), self._known_words, self._spelling)

    def room_spelled_by_number(self, instruction: str) -> str | None:
        """`spelling.room_spelled_by_number` with this map's rooms."""
        words = normalize(instruction).split()
        return room_spelled_by_number(words, self._rooms.values(), self._known_words)

    def outside_goal(self, instruction: str, node: int) -> str | None:
        """The goal clause, when the instruction names `node` only outside it ("I left my coat
        by the radiator but I need the gents": the radiator is an aside); else None."""
        goal = self.goal(instruction)
        own = self._node_words.get(node, frozenset())
        if goal is None or not own.isdisjoint(goal):
            return None
        return " ".join(goal)

    def goal_naming(self, instruction: str, node: int) -> str | None:
        """The goal clause, when the instruction has one and it names `node`, and no other
        clause asks for something too ("I need the toilet, then take me to CB204" asks for
        two places: the class-conflict guard reads all of it); else None."""
        goal = self.goal(instruction)
        own = self._node_words.get(node, frozenset())
        if goal is None or own.isdisjoint(goal):
            return None
        parts = [c for c in clauses(instruction) if not c.background and c.words != goal]
        if any(c.request for c in parts):
            return None
        # "the toilet first, and after that take me to CB202": a place named in a sequence.
        if not _SEQUENCE.isdisjoint(normalize(instruction).split()) and any(
            self.asked_classes(" ".join(c.words)) for c in parts
        ):
            return None
        return " ".join(goal)

    def _match(
        self, text: str, best: int, score: float, rival: tuple[float, int] | None, margin: float
    ) -> dict[str, Any]:
        """The record's `extra.semantic_match` for target `best` over `rival`."""
        s2 = rival[0] if rival else 0.0
        return {
            "target": self.targets[best].key,
            "phrase": self._best_phrase(text, best),
            "score": round(score, 4),
            "runner_up": None if rival is None else self.targets[rival[1]].key,
            "runner_up_score": round(s2, 4),
            "margin": round(score - s2, 4),
            "threshold": self.tunables.threshold,
            "margin_required": margin,
            "model_id": self.model_id,
            "affordances_md5": self.vocabulary.md5,
        }

    def within_class(
        self,
        instruction: str,
        classes: frozenset[str],
        landmark: int | None = None,
        avoid: frozenset[int] = frozenset(),
    ) -> Verdict | None:
        """The instance of the one class an instruction asks for when Steps 2-4 answered another
        ("the heater on the south wall": Step 4 found the south window): the class's only
        instance; with `landmark` (the place Steps 2-4 found, named after "near", "by"...), the
        instance clearly nearest to it ("the lab next to the men's toilet"); else the one whose
        own description stands out among its siblings by `POI_MARGIN` ("the plant in the
        north-east corner"). None: no one instance stands out."""
        if len(classes) == 1:
            by_value = self._named_instance(instruction, next(iter(classes)), avoid)
            if by_value is not None:
                return by_value
        if len(classes) != 1 or self.language_of(instruction) not in self.languages:
            return None
        (cls,) = classes
        mine = {
            k
            for k, t in enumerate(self.targets)
            if t.key.startswith("poi:")
            and self.env.pois[t.pois[0]].class_name == cls
            and not t.nodes & avoid
        }
        if not mine:
            return None
        core = REQUEST.sub("", normalize(instruction))
        ranked = self.scores(core)
        own = [(sc, k) for sc, k in ranked if k in mine]
        (s1, k1) = own[0]
        best = self.targets[k1]
        sibling = next(((sc, k) for sc, k in own[1:] if self.targets[k].nodes != best.nodes), None)
        s2 = sibling[0] if sibling else 0.0
        info = self._match(core, k1, s1, sibling, POI_MARGIN)
        info["choice"] = f"asked_class:{cls}"
        (node,) = best.nodes
        if sibling is None:
            # Its only instance, if it is where the instruction says: "a seat by the radiator",
            # "the chair on the south side" are not the chair up north.
            words = normalize(instruction).split()
            if landmark is not None and not self.near_landmark(node, landmark):
                return None
            if self.direction_clash(words, node, classes) is not None:
                return None
            return Verdict(node, f"asked class {cls!r}: its only instance {best.key}", info)
        if landmark is not None:
            # Where it is said to be is geometry, which the map knows better than the words of
            # its descriptions ("near toilets" is said of one lab; both toilets are places).
            pois = [self.env.pois[self.targets[k].pois[0]] for k in mine]
            near = nearest_clear(anchor(self.env, landmark, cls), pois)
            if near is None:
                return None
            info["choice"] = f"nearest_to:{self.env.nodes[landmark].name}"
            why = f"asked class {cls!r}: node {near} is nearest to node {landmark}"
            return Verdict(near, why, info)
        clash = self.direction_clash(normalize(instruction).split(), node)
        if s1 >= self.tunables.threshold and s1 - s2 >= POI_MARGIN and clash is None:
            why = f"asked class {cls!r}: {best.key} score {s1:.3f} stands out by {s1 - s2:.3f}"
            return Verdict(node, why, info)
        return None

    def _named_instance(self, instruction: str, cls: str, avoid: frozenset[int]) -> Verdict | None:
        """The one instance of `cls` the instruction names by a value no sibling has ("the
        women's loo past CB204", "toaleta bărbaților de lângă CB202"), else None."""
        said = self.english_words_of(normalize(instruction).split())
        words = set(said)
        pois = self.env.pois
        mine = [i for i, p in enumerate(pois) if p.class_name == cls]
        at = {pois[i].nearest_node_id for i in mine}
        # A value word that also names another place ("exit" of the hall exit) names that one.
        elsewhere = {w for n, ws in self._node_words.items() if n not in at for w in ws}
        cues = {i: self._cues.get(i, frozenset()) - elsewhere for i in mine}
        named = {
            pois[i].nearest_node_id
            for i in mine
            if (cues[i] - {w for j in mine if j != i for w in cues[j]}) & words
        } - avoid
        if len(named) != 1:
            return None
        (node,) = named
        mine_at = (
            k for k, t in enumerate(self.targets)
            if t.key.startswith("poi:") and t.nodes == {node} and pois[t.pois[0]].class_name == cls
        )  # fmt: skip
        k1 = next(mine_at, None)
        if k1 is None:  # the named instance has no document of its own to score against
            return None
        core = REQUEST.sub("", normalize(" ".join(said)))
        s1 = next(sc for sc, k in self.scores(core) if k == k1)
        info = self._match(core, k1, s1, None, POI_MARGIN)
        info["choice"] = f"named_value:{cls}"
        why = f"asked class {cls!r}: it names {self.targets[k1].key} by its value"
        return Verdict(node, why, info)

    def placed(
        self,
        instruction: str,
        classes: frozenset[str],
        pose: Pose | None,
        avoid: frozenset[int] = frozenset(),
    ) -> Verdict | None:
        """The instance of the one asked class the instruction places by its own description's
        words ("the plants on the south wall", "the westernmost of the south-wall plants"):
        `placement.place`; several acceptable ones go to the nearest to the robot."""
        if len(classes) != 1:
            return None
        (cls,) = classes
        pois = self.env.pois
        mine = [
            i for i, p in enumerate(pois) if p.class_name == cls and p.nearest_node_id not in avoid
        ]
        words = self.english_words_of(normalize(instruction).split())
        heads = self._class_heads.get(cls, frozenset())
        plural = any(w.endswith("s") and w[:-1] in heads for w in words)
        rooms = [self._rooms.get(i, "") for i in mine]
        got = place(words, [self._where[i] for i in mine], rooms, plural)
        if got is None:
            return None
        if not got.chosen:
            why = f"semantic_placement: {got.rank!r} is not one {cls}"
            return Verdict(None, why, {})
        chosen = [pois[mine[k]] for k in got.chosen]
        if len({p.nearest_node_id for p in chosen}) > 1:
            if pose is None:
                return None
            chosen.sort(key=lambda p: (euclidean(pose.x, pose.y, p.x, p.y), p.obj_id))
        poi = chosen[0]
        keys = {t.key: k for k, t in enumerate(self.targets)}
        core = REQUEST.sub("", normalize(" ".join(words)))
        ranked = self.scores(core)
        k1 = keys[f"poi:{poi.obj_id}"]
        s1 = next(sc for sc, k in ranked if k == k1)
        info = self._match(core, k1, s1, None, POI_MARGIN)
        how = " ".join((*got.area, got.rank or "")).strip()
        info["choice"] = f"placed:{how}"
        why = f"asked class {cls!r} placed by {how!r}: {poi.obj_id}"
        if len(got.chosen) > 1:
            why += f" (nearest of {len(got.chosen)})"
        return Verdict(poi.nearest_node_id, why, info)

    def _beside(self, words: list[str], asked: frozenset[str]) -> int | None:
        """The node of the one single-instance class an instruction names as a landmark ("next
        to the black chair"), when it asks for one other class; else None."""
        if len(asked) != 1:
            return None
        nodes = {
            self._single[c]
            for a, _, cs in self._mentions.find(words)
            if after_landmark(words, a)
            for c in cs
            if c not in asked and c in self._single
        }
        return next(iter(nodes)) if len(nodes) == 1 else None

    def _beside_class(
        self, words: list[str], asked: frozenset[str], avoid: frozenset[int]
    ) -> Verdict | None:
        """What is asked for beside a class of several instances ("a seat by the window"): the
        instance of the rest's target ("a seat": the chair or the radiator) nearest to any
        instance of that class, when it is within `BESIDE_M` and clearly the nearest. The model
        reads "seat by the window" as half the window, half a seat, and the margin is lost."""
        marks = {
            c for a, _, cs in self._mentions.find(words) if after_landmark(words, a) for c in cs
        }
        if len(marks) != 1 or next(iter(marks)) in self._single:
            return None
        (mark,) = marks
        if asked:
            # "a seat by the window" ("seat" names the chair): the asked class's one instance,
            # if it is beside one of the mark's; a class of several is placed by the other
            # rules (`_beside`, `within_class`).
            if len(asked) != 1 or mark in asked or next(iter(asked)) not in self._single:
                return None
            (cls,) = asked
            key = f"class:{cls}"
            k = next((k for k, t in enumerate(self.targets) if t.key == key), None)
            if k is None:
                return None
            score = next(sc for sc, j in self.scores(_core(" ".join(words))) if j == k)
            return self._nearest_beside(self.targets[k], mark, avoid, score, " ".join(words))
        rest = self._rest(words)
        if rest is None:
            return None
        ranked = [(sc, k) for sc, k in self.scores(_core(rest)) if self.targets[k].pois]
        if not ranked:
            return None
        s1, k1 = ranked[0]
        best = self.targets[k1]
        pois = self.env.pois
        if any(pois[i].class_name == mark for i in best.pois) or len(best.pois) < 2:
            return None
        rival = next((sc for sc, k in ranked[1:] if self._rivals(best, self.targets[k])), 0.0)
        tun = self.tunables
        # The rest is scored without the guards a whole instruction passes, so it must clear
        # the threshold by the margin ("stretch my legs near some plants" is seating at 0.50).
        if s1 < tun.threshold + tun.margin or s1 - rival < tun.margin:
            return None
        return self._nearest_beside(best, mark, avoid, s1, rest)

    def _nearest_beside(
        self, best: Target, mark: str, avoid: frozenset[int], s1: float, rest: str
    ) -> Verdict | None:
        """`best`'s instance nearest an instance of class `mark`, within `BESIDE_M` and at
        most half the next one's distance; else None."""
        pois = self.env.pois
        at = [p for p in pois if p.class_name == mark]
        dist = sorted(
            (min(math.hypot(pois[i].x - m.x, pois[i].y - m.y) for m in at), i)
            for i in best.pois
            if pois[i].nearest_node_id not in avoid
        )
        if not dist or dist[0][0] > BESIDE_M or (len(dist) > 1 and dist[1][0] < 2 * dist[0][0]):
            return None
        d, i = dist[0]
        why = (
            f"{best.key} beside a {mark}: {pois[i].obj_id} at {d:.2f} m of one ({rest!r} {s1:.3f})"
        )
        return Verdict(pois[i].nearest_node_id, why, {"target": best.key, "score": round(s1, 4)})

    def asked_classes(self, instruction: str) -> frozenset[str]:
        """The classes an instruction names as what it wants (not after "near", "along"...)."""
        words = normalize(instruction).split()
        return frozenset(
            c for a, _, cs in self._mentions.find(words) if not after_landmark(words, a) for c in cs
        )

    def class_conflict(self, instruction: str, held: frozenset[str]) -> str | None:
        """The class the instruction asks for, when the answer (of classes `held`) is none of
        the classes it names ("the plant in the north-east corner" answered with the north
        window, whose `side` is north)."""
        words = normalize(instruction).split()
        # "the exit side of CB203", "the CB203 exit door": with a room named, a class named
        # only by a room part's words ("exit" also names the emergency exits) is that part.
        room = not set(self._rooms.values()).isdisjoint(words)
        parts = PART_WORDS.union(*PART_ROLES.values())
        named = frozenset(
            c
            for a, b, cs in self._mentions.find(words)
            if not after_landmark(words, a) and not (room and parts.issuperset(words[a:b]))
            for c in cs
        )
        if not named or not named.isdisjoint(held):
            return None
        return ", ".join(sorted(named))

    def _second_place(self, words: list[str], best: Target) -> dict[str, Any] | None:
        """A place the instruction names that is not what the rest of it asks for.

        "after using the toilet I want to rest" names the restroom, but without that word it
        asks for a seat: the named place may be a distractor, so the step does not guess.
        """
        rest = self._rest(words)
        if rest is None or not THEM.isdisjoint(rest.split()):
            return None  # "the plants look dry, I want to water them": the rest is about them
        spans = self._mentions.find(words)
        ranked = self.scores(rest)
        s, i = ranked[0]
        other = self.targets[i]
        if s < self.tunables.threshold or not other.nodes or not other.nodes.isdisjoint(best.nodes):
            return None
        # The named place must lose clearly once its name is gone, or the rest is just filler.
        kept = next(sc for sc, j in ranked if j == self.targets.index(best))
        if s - kept < MASKED_MARGIN:
            return None
        named = sorted({c for _, _, cs in spans for c in cs})
        return {"named": ", ".join(named), "target": other.key, "score": round(s, 4)}

    def _rest(self, words: list[str], names: frozenset[str] | None = None) -> str | None:
        """The instruction without the classes it names (with `names`: without those words
        instead), when something else is left."""
        if names is None:
            cut = {k for a, b, _ in self._mentions.find(words) for k in range(a, b)}
        else:
            cut = {k for k, w in enumerate(words) if w in names}
        if not cut:
            return None
        rest = REQUEST.sub("", " ".join(w for k, w in enumerate(words) if k not in cut))
        # "the closest": which instance, not what (the rest must ask for something else).
        asked = {w for w in rest.split() if len(w) > 1} - STOPWORDS - NEEDS - PROXIMITY_WORDS
        # "please, it's urgent" asks for nothing else, nor "leave through the" (hall exit)
        if not asked - FILLER - _BARE_PREPOSITIONS:
            return None
        return rest

    def _answer_words(self, node: int) -> frozenset[str]:
        """The words naming `node` and its POIs' naming values; for a part of a room, the
        words naming parts ("the main entrance door of CB203": "door" is CB203's)."""
        own = set(self._node_words.get(node, frozenset()))
        at = [i for i, p in enumerate(self.env.pois) if p.nearest_node_id == node]
        # Where it is said to be ("caloriferul de pe peretele de sud": its "South wall") is
        # the answer described, not another place, unless a word names another node.
        elsewhere = {w for n, ws in self._node_words.items() if n != node for w in ws}
        elsewhere -= {w for root, said in COMPASS.items() for w in (root, *said)}  # a side only
        for i in at:
            own |= self._cues.get(i, frozenset())
            own |= self._where[i] - STOPWORDS - elsewhere
            for root, said in COMPASS.items():  # "south": "southern", "sudic" too
                if root in self._where[i]:
                    own |= {f"{root}ern", f"{root}erly", *said}
        if any(i in self._rooms for i in at):
            own |= PART_WORDS | _ROOM_NOUNS
        return frozenset(own)

    def guard_text(self, instruction: str, node: int) -> str | None:
        """What `guard` embeds: the instruction without the words naming `node` (None: nothing
        is left that could ask for another place). Romanian is read through its gloss."""
        rest = self._rest(normalize(instruction).split(), self._answer_words(node))
        if rest is None or self.language_of(instruction) in self.languages:
            return rest
        gloss = self.english(rest)[0]
        text = None if gloss is None else REQUEST.sub("", normalize(gloss))
        return text if text and self.asks_something(text) else None

    def placed_by(self, instruction: str, node: int) -> bool:
        """Whether the instruction names `node` as what its goal is near ("next to the men's
        toilet", "lângă intrarea în hol"), not as an origin ("from", "leaving"), in its goal
        clause ("it's hot next to the radiator, take me to the window" places nothing)."""
        goal = self.goal(instruction)
        words = normalize(instruction).split() if goal is None else list(goal)
        own = self._node_words.get(node, frozenset())
        for k, w in enumerate(words):
            if w not in own or (k > 0 and words[k - 1] in own):
                continue
            # One modifier may stand between ("near the black chair").
            before = [b for b in words[:k] if b not in ("the", "a", "an")][-3:]
            if any(b in NEAR for b in before[-2:]):
                return True
            if any(p in NEAR_PAIRS for p in itertools.pairwise(before)):
                return True
        return False

    def without_landmark(self, instruction: str, node: int) -> str | None:
        """`landmarks.without_landmark` for `node`'s words."""
        return without_landmark(instruction, self._node_words.get(node, frozenset()))

    def without_origins(
        self, instruction: str
    ) -> tuple[str, frozenset[int], frozenset[int]] | None:
        """`landmarks.without_origins` on this map."""
        return without_origins(instruction, self._node_words, self.env)

    @staticmethod
    def is_origin(word: str) -> bool:
        """`landmarks.is_origin`."""
        return is_origin(word)

    def beside_at(self, key: str | None, node: int, instruction: str) -> bool:
        """Whether target `key` is an object of another class at the `node` of a room the
        instruction names as a landmark (the extinguisher at CB202's door), not that room."""
        target = next((t for t in self.targets if t.key == key), None)
        if target is None:
            return False
        order = normalize(instruction).split()
        words = set(order)
        pois = self.env.pois
        named = {
            pois[i].class_name for i, r in self._rooms.items()
            if pois[i].nearest_node_id == node and not words.isdisjoint(r.split())
        }  # fmt: skip
        kinds = {pois[i].class_name for i in target.pois if pois[i].nearest_node_id == node}
        # Another class named too ("...; today I'm inspecting the emergency exits"): which one
        # is asked is not clear.
        said = {c for _, _, cs in self._mentions.find(order) for c in cs} - named
        return bool(named) and bool(kinds) and kinds.isdisjoint(named) and said <= kinds

    def near_landmark(self, answer: int, landmark: int) -> bool:
        """`geometry.near_landmark` on this map, the landmark named by its node's words."""
        return near_landmark(
            self.env, answer, landmark, self._node_words.get(landmark, frozenset())
        )

    def landmark(self, instruction: str, node: int) -> str | None:
        """`landmarks.landmark` for `node`'s words."""
        return landmark(instruction, self._node_words.get(node, frozenset()))

    def another(self, instruction: str, node: int) -> str | None:
        """The class asked for as "another"/"a different" one when `node` is of it and named
        ("CB204 is too crowded, find me another lab"): not the place named, so not the answer."""
        words = normalize(instruction).split()
        own = self._node_words.get(node, frozenset())
        if own.isdisjoint(words):
            return None
        held = {p.class_name for p in self.env.pois if p.nearest_node_id == node}
        for a, _, classes in self._mentions.find(words):
            if not OTHER.isdisjoint(words[max(0, a - 2) : a]) and held & set(classes):
                return next(c for c in classes if c in held)
        return None

    def guard(self, instruction: str, node: int) -> dict[str, Any] | None:
        """Whether a deterministic answer (Steps 2-6) names a place the instruction does not ask
        for: "I was at the radiator, now I need the loo" names the radiator (Step 2), and without
        the names of places it asks for the restroom. Then the answer is a guess, and escalates.
        A goal clause naming `node` is what is read ("I came in through the hall entrance and
        got lost, I need the CB203 entrance": the hall entrance is the aside)."""
        goal = self.goal(instruction)
        if goal is not None and not self._node_words.get(node, frozenset()).isdisjoint(goal):
            instruction = " ".join(goal)
        rest = self.guard_text(instruction, node)
        if rest is None:
            return None
        ranked = self.scores(rest)
        s, i = ranked[0]
        other = self.targets[i]
        if s < self.tunables.threshold or not other.nodes or node in other.nodes:
            return None
        kept = next((sc for sc, j in ranked if node in self.targets[j].nodes), 0.0)
        if s - kept < MASKED_MARGIN:
            return None
        return {
            "named": self.env.nodes[node].name,
            "target": other.key,
            "score": round(s, 4),
            "named_score": round(kept, 4),
            "model_id": self.model_id,
            "affordances_md5": self.vocabulary.md5,
        }

    def named_nodes(self, instruction: str, key: str) -> set[int]:
        """The nodes of the instances of target `key` that the instruction names apart from
        their siblings ("the women's restroom would do" names restroom_women)."""
        target = next((t for t in self.targets if t.key == key), None)
        if target is None or len(target.pois) < 2:
            return set()
        v = self._named_instances(target, {"score": 0.0}, frozenset(normalize(instruction).split()))
        if v is None:
            return set()
        return set(target.nodes) if v.node_id is None else {v.node_id}

    def _named_instances(
        self, best: Target, info: dict[str, Any], words: frozenset[str]
    ) -> Verdict | None:
        """The instance of a class the instruction names by a value that sets it apart
        ("I'm a lady and need the loo": `type: women`), or an escalation when it names two."""
        cues = {i: self._cues.get(i, frozenset()) for i in best.pois}
        shared = frozenset.intersection(*cues.values()) if cues else frozenset()
        hit = {i for i, c in cues.items() if (c - shared) & words}
        nodes = {self.env.pois[i].nearest_node_id for i in hit}
        if not nodes:
            return None
        if len(nodes) > 1:
            names = ", ".join(sorted(self.env.pois[i].obj_id for i in hit))
            return Verdict(None, f"semantic_conflict: it names {names}", info)
        (node,) = nodes
        p = self.env.pois[min(hit)]
        info["choice"] = f"named:{p.obj_id}"
        why = f"{best.key} score {info['score']:.3f}, it names {p.obj_id!r}"
        return Verdict(node, why, info)

    def _choose(
        self,
        best: Target,
        ranked: list[tuple[float, int]],
        pose: Pose | None,
        info: dict[str, Any],
        ordered: list[str],
        whole: Sequence[str] = (),
    ) -> Verdict:
        words = frozenset(ordered)
        if len(best.nodes) == 1:
            (node,) = best.nodes
            info["choice"] = "single"
            return Verdict(
                node, f"{best.key} score {info['score']:.3f}, margin {info['margin']:.3f}", info
            )
        pois = self.env.pois
        # The instance may be named outside the goal clause ("I need to change a diaper, the
        # women's restroom would do").
        named = self._named_instances(best, info, words | frozenset(whole))
        if named is not None:
            return named
        inside = {f"poi:{pois[i].obj_id}": i for i in best.pois}
        own = [(s, inside[self.targets[i].key]) for s, i in ranked if self.targets[i].key in inside]
        if len(own) > 1:
            (s_a, a), rest = own[0], own[1:]
            other = next(
                (s for s, b in rest if pois[b].nearest_node_id != pois[a].nearest_node_id), None
            )
            if other is None or s_a - other >= POI_MARGIN:
                info["choice"] = f"poi:{pois[a].obj_id}"
                why = f"{best.key} score {info['score']:.3f}, its {pois[a].obj_id!r} stands out"
                return Verdict(pois[a].nearest_node_id, why, info)
        cls = {pois[i].class_name for i in best.pois}
        landmarks = sorted({c for _, _, cs in self._mentions.find(ordered) for c in cs} - cls)
        if landmarks:
            # "the lab next to the toilets": the nearest lab would ignore where it is said to be.
            why = f"semantic_relational: {best.key} placed by {', '.join(landmarks)}, not nearest"
            return Verdict(None, why, info)
        # "my back is killing me": a body part, not where ("the back door").
        where = sorted(
            {w for w in ordered if w in WHERE}
            - {w for k, w in enumerate(ordered) if k and ordered[k - 1] in POSSESSIVE_BEFORE}
        )
        if where:
            # "the lab at the far east end": the nearest lab would ignore where it is said to be.
            why = f"semantic_qualifier: {best.key} placed by {' '.join(where)!r}, not nearest"
            return Verdict(None, why, info)
        which = definite(ordered, self._mentions.find(ordered), self._numbered & cls)
        if which is not None:
            why = f"semantic_which: {which} names one of its rooms, not which"
            return Verdict(None, why, info)
        if pose is None:
            return Verdict(
                None, f"semantic_needs_pose: nearest of {best.key} asked without a robot pose", info
            )
        dist = sorted((euclidean(pose.x, pose.y, pois[i].x, pois[i].y), i) for i in best.pois)
        (d1, p1) = dist[0]
        near = [
            i
            for d, i in dist[1:]
            if d - d1 < PROXIMITY_NEAR_TIE_M and pois[i].nearest_node_id != pois[p1].nearest_node_id
        ]
        if near:
            return Verdict(
                None, f"near_tie_semantic: {pois[p1].obj_id} vs {pois[near[0]].obj_id}", info
            )
        info["choice"] = f"nearest:{pois[p1].obj_id}"
        why = f"{best.key} score {info['score']:.3f}, nearest is {pois[p1].obj_id!r} at {d1:.2f} m"
        return Verdict(pois[p1].nearest_node_id, why, info)


def write_vectors(env: Environment) -> tuple[Path, int]:
    """Embed every phrase of the map (not the digest's) into `classes.vectors.npz` beside its
    `classes.yaml`; returns the path and the number of phrases."""
    from sasctl.resolve.semantic.store import store_path, write_store

    step = SemanticStep(env, ())
    path = step.vocabulary.path or vocabulary_path(env)
    step.load(use_store=False)
    phrases = [p for t in step.targets for p in t.phrases]
    assert step._matrix is not None
    unique = {p: i for i, p in enumerate(phrases)}
    texts = sorted(unique)
    write_store(store_path(path), step.model_id, texts, step._matrix[[unique[t] for t in texts]])
    return store_path(path), len(texts)
