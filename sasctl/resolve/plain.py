"""Instructions that only ask for a place by its name, which the semantic cascade's guards leave
as Steps 2-3 answered them.

With `--cascade semantic` a Step 2-6 answer is checked against the rest of the instruction (a
goal clause elsewhere, a landmark, another class asked for, a second request), and those checks
build the semantic step: ~45 ms of imports (yaml, the step's modules) and its vocabulary, for an
instruction Algorithm 1 answers in microseconds. An instruction that is a plain request ("go
to", "take me to the", "du-mă la", or nothing) followed by exactly a node's name or the obj_id
of a POI at it gives the guards nothing to question: one clause, no word before the name making
it a landmark, no class but the node's own, nothing left once the name is gone. The resolver
answers it as Algorithm 1 does, without building the step; tests/test_semantic_lazy.py checks
every form here on every shipped map against the guards themselves, so a change to the guards
that would question one of them fails there.
"""

from __future__ import annotations

import re

from sasctl.env import Environment
from sasctl.resolve.labels import Labels, PhraseIndex
from sasctl.resolve.lexicon import synonym_index
from sasctl.text import STOPWORDS, normalize

# Normalised words before the name; each word is one the guards read as part of a request
# (`semantic.words.REQUEST`) or as a stop word.
REQUESTS = frozenset(
    tuple(form.split())
    for form in (
        "", "go to", "go to the", "take me to", "take me to the", "bring me to",
        "bring me to the", "please go to", "please go to the", "please take me to",
        "please take me to the", "go", "du ma la",
    )
)  # fmt: skip
# Steps 2 and 3 answer a name; Step 4's attribute values and Steps 5-6's classes are left to the
# guards.
NAME_STEPS = frozenset({2, 3})
# What starts a new clause for the guards (`semantic.clauses.CLAUSE_END`: "go, to cb204" has a
# goal clause "go"); only a final ".", "!" or "?" is allowed.
CLAUSE_MARK = re.compile(r"[,;:.!?()\u2013\u2014]|\s-\s")
# Words that open or close a clause for the guards wherever they stand (`semantic.clauses`:
# contrast words and mid-sentence subordinators): a name holding one ("after_lab") is read as
# two clauses there, so it is left to the guards. (A test keeps this a superset of theirs.)
CLAUSE_WORDS = frozenset(
    "but however though although instead so then yet whereas meanwhile dar insa ci deci apoi iar "
    "totusi after before when while because once until dupa inainte cand".split()
)
Words = tuple[str, ...]


def one_clause(instruction: str) -> bool:
    """Whether the text has no punctuation that could start a second clause."""
    return CLAUSE_MARK.search(instruction.rstrip().rstrip(".!?")) is None


class PlainRequests:
    """Which instructions ask for a node by its name alone (built on first use, per map)."""

    def __init__(self, env: Environment, labels: Labels) -> None:
        self._env = env
        self._labels = labels
        self._names: dict[int, list[Words]] | None = None
        self._synonyms: PhraseIndex[str] | None = None

    def _names_of(self, node: int) -> list[Words]:
        if self._names is None:
            names: dict[int, list[Words]] = {}
            for p in self._env.pois:
                names.setdefault(p.nearest_node_id, []).append(tuple(normalize(p.obj_id).split()))
            self._names = names
        found = [tuple(normalize(self._env.nodes[node].name).split()), *self._names.get(node, [])]
        # A stop word inside a name would stand between its words for the landmark test.
        return [n for n in found if n and STOPWORDS.isdisjoint(n) and CLAUSE_WORDS.isdisjoint(n)]

    def asks_by_name(self, instruction: str, words: Words, node: int, step: int) -> bool:
        """Whether the instruction (`words`: normalised) is a plain request followed by the
        name of `node`, as Step `step` answered it."""
        if step not in NAME_STEPS or not one_clause(instruction):
            return False
        for name in self._names_of(node):
            k = len(words) - len(name)
            if k >= 0 and words[k:] == name and words[:k] in REQUESTS:
                return True
        return False

    def own_classes(self, words: Words, held: frozenset[str]) -> bool:
        """Whether every class the words name, by its name, head noun or a synonym (as the
        guards read them: "lab", "toilet"), is one of `held`, the answer's: the guards ask
        for a named class only when the answer is none of them."""
        if self._synonyms is None:
            self._synonyms = synonym_index(self._labels)
        named = self._labels.classes.payloads(words) | self._synonyms.payloads(words)
        return named <= held
