"""Wrong answers a reviewer found in round 6's semantic rules, each a test of its cause:
"the ones"/"those" in a negation stay vague unless an area is read; an area is what a
description opens with, never one with a kept instance amid the excluded ones; the landmark
echo only when nothing but the class is asked; a one-instance class is near a room, or in it,
only when it is at it or described by it; what "is empty" is unavailable; "the other one" is
one node left; a goal clause read alone only beside background; other things on a wall.

Instructions of the review, not the evaluation sets' (those are scored by the benchmark).
"""

from __future__ import annotations

from sasctl.env import default_env
from sasctl.resolve.semantic.areas import excluded_by_area
from sasctl.resolve.semantic.other import other_node
from tests.test_semantic import MID
from tests.test_semantic_clauses import _pair

PLANTS = frozenset({"potted plant"})


def _escalates(*instructions: str) -> None:
    _, sem = _pair()
    for text in instructions:
        r = sem.resolve(text, MID)
        assert r.node_id is None, (text, r.node_id, r.reason)


def test_the_ones_of_a_negation_stay_vague_when_the_rest_names_another_class() -> None:
    _escalates(
        "any plant except the ones on the south wall, or the window",
        "I'd like a plant but not the ones on the south wall, the radiator is fine too",
    )
    _, sem = _pair()
    assert sem.resolve("any plant except the ones on the south wall", MID).node_id in (13, 14)


def test_an_area_is_a_descriptions_opening_words_not_a_rank_or_a_cluster() -> None:
    _escalates(
        "any plant except the ones on the east side",
        "any plant except those in the east",
        "any plant, not the ones on the east wall",
        "orice plantă, dar nu cele de pe peretele de vest",
    )
    pois = default_env().pois
    assert excluded_by_area(pois, "the ones on the east side".split(), PLANTS) == frozenset()
    assert excluded_by_area(pois, "the ones on the south wall".split(), PLANTS) == {19, 20, 21}
    # Two compass words are a corner, said by the rank words: plant_4 ("North area, easternmost").
    assert excluded_by_area(pois, "the plant in the north east corner".split(), PLANTS) == {13}


def test_a_rival_stands_when_the_instruction_says_more_than_the_class() -> None:
    _escalates(
        "where is the toilet on the second floor?",
        "where's the toilet in the dorm?",
        "where are the toilets in the other wing?",
        "but where's the plant shop?",
        "where's the plant shop, please?",
        "meanwhile, where's the plant shop?",
    )


def test_a_one_instance_class_is_near_or_in_a_room_only_as_its_description_says() -> None:
    _escalates(
        "the red thing on the wall next to CB204's door",
        "chestia roșie de pe perete de lângă CB204",
        "there's a red canister on the wall in CB203, where is it?",
        "the red thing on the wall next to CB203's door",
    )
    _, sem = _pair()
    assert sem.resolve("the red thing on the wall next to CB202's door", MID).node_id == 8
    # A room named outside the goal clause is an aside.
    r = sem.resolve("There's smoke coming out of CB203, where's the extinguisher?", MID)
    assert r.node_id == 8


def test_what_is_said_to_be_empty_is_unavailable() -> None:
    _escalates("the red cylinder on the wall is empty", "the extinguisher is used up")


def test_the_other_one_is_the_one_node_left() -> None:
    _escalates(
        "not the entrance, the other one",
        "not CB203, the other one",
        "not CB204, the other one",
        "not plant 4, the other one",
        "not plant 2, the other ones",
    )
    _, sem = _pair()
    assert sem.resolve("not the main entrance of CB203, the other one", MID).node_id == 23
    env = default_env()
    assert other_node(env, frozenset({22}), "the main entrance of cb203".split()) == 23
    assert other_node(env, frozenset({22}), "the entrance".split()) is None
    assert other_node(env, frozenset({4}), "the ladies room".split()) == 0


def test_two_requests_in_a_row_are_not_read_as_the_last_one() -> None:
    _escalates(
        "I need the toilet, then take me to CB204",
        "the toilet first, and after that take me to CB202",
    )
    _, sem = _pair()
    r = sem.resolve("the toilets were busy, so just take me to CB203's main entrance", MID)
    assert r.node_id == 22


def test_other_things_on_a_wall_are_not_the_extinguisher() -> None:
    _escalates("the red sign on the wall", "the red button on the wall")


def test_a_class_and_its_only_instance_must_be_where_the_instruction_says() -> None:
    _escalates(
        "the window on the western side",
        "a seat by the radiator",
        "the chair on the south side",
        "scaunul de lângă geamul de sud",
    )
    _, sem = _pair()
    assert sem.resolve("the chair by the north window", MID).node_id == 15
    assert sem.resolve("a seat by the window", MID).node_id == 15


def test_saying_only_what_is_over_asks_for_nothing() -> None:
    _escalates("the lecture's over", "cursul s-a terminat")
    _, sem = _pair()
    assert sem.resolve("the lecture's over, I need the toilet", MID).node_id in (0, 4)
