"""The semantic cascade never answers what a negation excludes, nor reads a dismissal as a
request (review of round 5): a room's part negated by its role ("not the exit of CB203") is
that part, and a negated state or verb said of a place dismisses the place."""

from __future__ import annotations

import pytest

from sasctl.env import Pose
from tests.test_semantic_clauses import _pair

NEAR_EXIT = Pose(8.2, 3.6)  # CB203's exit side is the part nearest the robot
NEAR_ENTRANCE = Pose(8.2, 1.7)


@pytest.mark.parametrize(
    ("text", "pose", "part"),
    [
        ("not the exit of CB203, take me to CB203", NEAR_EXIT, 23),
        ("not the exit of CB203 — the exit side", NEAR_EXIT, 23),
        ("not the entrance of CB203, go to CB203", NEAR_ENTRANCE, 22),
    ],
)
def test_a_negated_part_of_a_room_is_never_the_answer(text: str, pose: Pose, part: int) -> None:
    _, sem = _pair()
    r = sem.resolve(text, pose)
    assert r.node_id != part, r.reason
    if r.node_id is not None:
        assert part in r.forbidden_nodes


@pytest.mark.parametrize(
    "text",
    [
        "don't wait at the toilet, go on",
        "I don't remember asking for the toilet",
        "I don't know why you want the restroom",
        "the chair isn't comfortable",
        "the restroom is not ok",
        "the men's room doesn't work",
    ],
)
def test_a_dismissed_place_is_not_answered(text: str) -> None:
    _, sem = _pair()
    assert sem.resolve(text, Pose(4.5, 1.65)).node_id is None


@pytest.mark.parametrize(
    ("text", "node"),
    [("I don't know where the toilet is", 0), ("don't forget to take me to the restroom", 0)],
)
def test_a_verb_of_finding_still_asks(text: str, node: int) -> None:
    _, sem = _pair()
    assert sem.resolve(text, Pose(4.5, 1.65)).node_id in (node, 4)


@pytest.mark.parametrize(
    ("text", "gone"),
    [
        ("the black chair is taken, find me some other place to sit", 15),
        ("the radiator is occupied, I need to warm up", 9),
    ],
)
def test_a_place_said_to_be_unavailable_is_never_the_answer(text: str, gone: int) -> None:
    _, sem = _pair()
    r = sem.resolve(text, Pose(4.5, 1.65))
    assert r.node_id != gone
    assert r.node_id is not None or gone in r.forbidden_nodes


def test_an_unavailable_place_elsewhere_leaves_the_answer_alone() -> None:
    from sasctl.resolve.unavailable import unavailable_clauses

    assert unavailable_clauses("the chair is taken so take me to the radiator") == [
        ["the", "chair", "is", "taken"]
    ]
    _, sem = _pair()
    assert (
        sem.resolve("The chair is taken so take me to the radiator", Pose(4.5, 1.65)).node_id == 9
    )
    assert sem.resolve("I need a seat", Pose(4.5, 1.65)).node_id == 15
