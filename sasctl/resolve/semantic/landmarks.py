"""Places named as landmarks or origins, not destinations: "from CB204", "near the radiator",
"the lab tech in CB204", "out of CB202". Pure word functions over the words naming one node
(`own`: its name, obj_ids, classes); `SemanticStep` supplies them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from sasctl.env import Environment
from sasctl.resolve.semantic.words import (
    LANDMARK,
    LANDMARK_PAIRS,
    ORIGIN,
    PERSON_PLACE,
    PERSONS,
    POSTURE_AT,
    POSTURES,
    goes_near,
)
from sasctl.text import normalize

_ARTICLES = ("the", "a", "an")
# Where someone starts, for `without_origins` ("out of" is also "look out of the window").
STARTS = frozenset({"from", "leaving"})


def landmark(instruction: str, own: frozenset[str]) -> str | None:
    """The word before the name (words `own`) that makes it an origin or a landmark, if any."""
    words = normalize(instruction).split()
    for k, w in enumerate(words):
        if w not in own or (k > 0 and words[k - 1] in own):
            continue
        before = [b for b in words[:k] if b not in _ARTICLES][-3:]
        if before and before[-1] in LANDMARK and not goes_near(before[:-1], before[-1]):
            return before[-1]
        if (
            len(before) >= 2
            and before[-1] in PERSON_PLACE
            and before[-2] in PERSONS
            and not _attended(words[:k], before[-2])
        ):
            return " ".join(before[-2:])  # "the lab tech in CB204": whose, an origin
        if _posture(before):
            return " ".join(before[-3:])  # "someone sitting on the radiator": an origin
        pair = tuple(before[-2:])
        if len(pair) == 2 and pair in LANDMARK_PAIRS and not goes_near(before[:-2], pair[0]):
            return " ".join(pair)
    return None


# "I have a class in CB204", "I'm late for my class in CB202": a class the speaker has or
# goes to is where they go, not whose the room is ("my class in CB202 just ended").
_ATTEND = frozenset("have got attend attending late going".split())


def _attended(before: Sequence[str], person: str) -> bool:
    return person == "class" and not _ATTEND.isdisjoint(before[-8:])


def _posture(before: list[str]) -> bool:
    """Whether the words before a name are a person, a posture verb and a preposition."""
    return (
        len(before) >= 3
        and before[-3] in PERSONS
        and before[-2] in POSTURES
        and before[-1] in POSTURE_AT
    )


def without_landmark(instruction: str, own: frozenset[str]) -> str | None:
    """The instruction without the landmark phrase naming the place of words `own` ("I just
    came out of CB202 and need the toilet" -> "i just came and need the toilet"); None when
    there is none."""
    words = normalize(instruction).split()
    for k, w in enumerate(words):
        if w not in own or (k > 0 and words[k - 1] in own):
            continue
        three = [j for j in range(k) if words[j] not in _ARTICLES][-3:]
        before = three[-2:]
        if not before:
            continue
        if _posture([words[j] for j in three]):
            start = three[1]  # "someone sitting on the radiator said" -> "someone said"
        elif words[before[-1]] in LANDMARK:
            start = before[-1]
        elif len(before) == 2 and words[before[-1]] in PERSON_PLACE and words[before[0]] in PERSONS:
            start = before[-1]  # "the lab tech in CB204" -> "the lab tech"
        elif len(before) == 2 and (words[before[0]], words[before[1]]) in LANDMARK_PAIRS:
            start = before[0]
        else:
            continue
        end = k
        while end < len(words) and (words[end] in own or words[end] == "s"):
            end += 1
        return " ".join(words[:start] + words[end:])
    return None


def without_origins(
    instruction: str, node_words: Mapping[int, frozenset[str]], env: Environment
) -> tuple[str, frozenset[int], frozenset[int]] | None:
    """The instruction without each place named as where someone starts or comes from
    ("starting from CB202, take me to CB204" -> "starting take me to cb204"), those places'
    nodes, and the nodes of their classes; None when it names none so."""
    words = normalize(instruction).split()
    gone = {
        node
        for node, own in node_words.items()
        if not own.isdisjoint(words) and landmark(instruction, own) in STARTS
    }
    if not gone:
        return None
    text = instruction
    for node in sorted(gone):
        text = without_landmark(text, node_words[node]) or text
    # Where someone comes from is not where they go, nor, for a need the model reads, is its
    # kind ("out of the CB203 seminar, I need to tidy up": not another lab).
    kinds = {p.class_name for p in env.pois if p.nearest_node_id in gone}
    kin = {p.nearest_node_id for p in env.pois if p.class_name in kinds}
    return text, frozenset(gone), frozenset(kin)


def is_origin(word: str) -> bool:
    """Whether a landmark word makes its place an origin ("from", "out of", "tech in"), not a
    place the goal is near."""
    return word in ORIGIN or word.split()[0] in PERSONS
