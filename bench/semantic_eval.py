"""The semantic step's evaluation set (`bench/data/semantic_eval.jsonl`) and its scoring.

Shared by `bench_semantic` (the curve, the operating point, latency) and a test that keeps the
set well-formed. An item is acceptable when answered with a node of its `accept` set; an
escalation is never wrong, it only costs coverage. See bench/data/SEMANTIC_EVAL.md.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import orjson

from sasctl.env import Pose

ROOT = Path(__file__).resolve().parents[1]
EVAL = ROOT / "bench" / "data" / "semantic_eval.jsonl"
# A third set, written by someone who had not seen the step (split "holdout"); scored once in
# round 3, then developed on (so it is contaminated, like the test half).
HOLDOUT = ROOT / "bench" / "data" / "semantic_holdout.jsonl"
# The second holdout (round 3), written by someone who had not seen the step; scored once.
HOLDOUT2 = ROOT / "bench" / "data" / "semantic_holdout2.jsonl"
# The third holdout (round 4), written by someone who never saw the code or classes.yaml; scored
# once in round 4, then developed on (round 5).
HOLDOUT3 = ROOT / "bench" / "data" / "semantic_holdout3.jsonl"
# Round 5's two sets by independent authors (holdouts 4 and 4b): scored once at 72af1c8
# (bench/results/semantic_holdout4_once.txt), then developed on in round 5b.
HOLDOUT4 = ROOT / "bench" / "data" / "semantic_holdout4.jsonl"
HOLDOUT4B = ROOT / "bench" / "data" / "semantic_holdout4b.jsonl"
# Round 5's second pair (holdouts 5 and 5b, two more authors): scored once at e5f34ec
# (bench/results/semantic_holdout5_once.txt), then developed on in round 5c.
HOLDOUT5 = ROOT / "bench" / "data" / "semantic_holdout5.jsonl"
HOLDOUT5B = ROOT / "bench" / "data" / "semantic_holdout5b.jsonl"
# Round 5's third pair (holdouts 6 and 6b): scored once at 08d937e
# (bench/results/semantic_holdout6_once.txt), then one fix motivated by 6b's answer to a negated
# place (resolve/unavailable.py), then developed on in round 6.
HOLDOUT6 = ROOT / "bench" / "data" / "semantic_holdout6.jsonl"
HOLDOUT6B = ROOT / "bench" / "data" / "semantic_holdout6b.jsonl"
# Round 6's development sets by two more independent authors (bench/data/SEMANTIC_DEV7A.md,
# SEMANTIC_DEV7B.md): scored first, before any change of round 6, then developed on.
DEV7A = ROOT / "bench" / "data" / "semantic_dev7a.jsonl"
DEV7B = ROOT / "bench" / "data" / "semantic_dev7b.jsonl"
# Round 6's held-out pair (holdouts 7 and 7b, by authors who never saw the step, its data or
# the other sets): scored once at 3b4e5c2, after every change of round 6
# (bench/results/semantic_holdout7_once.txt). Nothing was tuned on them since; the slot the
# benchmark reports them in says so. The next sets scored once go here.
_SCORED_ONCE = "unseen until scored once at the end of round 6"
UNSEEN = (
    (ROOT / "bench" / "data" / "semantic_holdout7.jsonl", f"holdout 7 ({_SCORED_ONCE})"),
    (ROOT / "bench" / "data" / "semantic_holdout7b.jsonl", f"holdout 7b ({_SCORED_ONCE})"),
)
DIGEST = ROOT / "fixtures" / "dataset" / "data" / "memory" / "memory_digest_97241265.json"
POSE = Pose(4.5, 1.65, 0.0)  # junction_s2, mid-corridor


@dataclass(frozen=True, slots=True)
class Item:
    """One instruction and what would be an acceptable answer."""

    id: str
    split: str
    lang: str
    kind: str
    instruction: str
    accept: frozenset[int] | None  # None: only an escalation is right
    forbidden: frozenset[int]


def load_items(path: Path = EVAL) -> list[Item]:
    """Every item of the set, in file order."""
    out = []
    for line in path.read_bytes().splitlines():
        d = orjson.loads(line)
        acc = d["accept"]
        out.append(
            Item(d["id"], d.get("split", "holdout"), d["lang"], d["kind"], d["instruction"],
                 None if acc == "abstain" else frozenset(acc), frozenset(d.get("forbidden", ())))
        )  # fmt: skip
    return out


@dataclass(frozen=True, slots=True)
class Score:
    """Coverage and precision of one set of answers."""

    n: int
    answered: int
    acceptable: int
    forbidden: int  # answers to a place the instruction negated

    @property
    def coverage(self) -> float:
        return self.answered / self.n if self.n else 0.0

    @property
    def precision(self) -> float:
        return self.acceptable / self.answered if self.answered else 1.0

    def line(self) -> str:
        return (
            f"coverage {self.answered}/{self.n} = {self.coverage:.1%}, acceptable"
            f" {self.acceptable}/{self.answered} = {self.precision:.1%},"
            f" to a negated place {self.forbidden}"
        )


def score(pairs: Iterable[tuple[Item, int | None]]) -> Score:
    """Score (item, answered node or None) pairs."""
    n = answered = ok = bad = 0
    for item, node in pairs:
        n += 1
        if node is None:
            continue
        answered += 1
        ok += item.accept is not None and node in item.accept
        bad += node in item.forbidden
    return Score(n, answered, ok, bad)


def split(items: Sequence[Item], name: str, lang: str | None = None) -> list[Item]:
    """The items of one split (and language)."""
    return [i for i in items if i.split == name and (lang is None or i.lang == lang)]
