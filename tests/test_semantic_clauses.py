"""The semantic cascade's clause rules: a place the instruction only mentions is not answered.

The rules read clause structure (contrast words, subordinators, where a request starts), so the
tests use instructions of their own, not the evaluation set's.
"""

from __future__ import annotations

from sasctl.env import Pose, default_env
from sasctl.resolve.resolver import Resolver
from sasctl.resolve.semantic.clauses import clauses, goal_clause
from tests.resolve_support import promotions
from tests.test_semantic import MID, step


def _pair() -> tuple[Resolver, Resolver]:
    env = default_env()
    return Resolver(env, promotions()), Resolver(env, promotions(), semantic=True)


# -- the clauses ----------------------------------------------------------------------------


def test_contrast_words_and_punctuation_split_clauses_and_the_last_request_is_the_goal() -> None:
    text = "I left my umbrella at the heater but now I want a window"
    assert [c.words[0] for c in clauses(text)] == ["i", "now", "i"]  # "I want" starts one
    assert goal_clause(text) == ("i", "want", "a", "window")
    assert goal_clause("the lift is broken; where are the stairs?") == ("where", "are", "the",
                                                                        "stairs")  # fmt: skip
    ro = goal_clause("Prietena mea e la birou, dar eu caut o fereastră")
    assert ro == ("caut", "o", "fereastra")


def test_a_subordinate_clause_is_background_even_when_it_asks() -> None:
    # The clause opened by "after" is what comes first, even when it holds a request word.
    parts = clauses("after we go and sit in room 9 take me to the door")
    assert parts[0].background and parts[0].request and not parts[1].background
    assert goal_clause("after we go and sit in room 9 take me to the door") == (
        "take", "me", "to", "the", "door")  # fmt: skip
    # "as vrea" (I would like) starts a request; it is not the subordinator "as".
    assert goal_clause("e frig aici, as vrea un radiator") == ("as", "vrea", "un", "radiator")


def test_one_clause_or_no_request_gives_no_goal_clause() -> None:
    assert goal_clause("take me to the lab next to the toilets") is None
    assert goal_clause("the window, the radiator") is None  # nothing is asked for
    assert goal_clause("the radiator, where is it?") is None  # "it" is the radiator
    assert goal_clause("I saw a chair, take me there") is None
    assert goal_clause("CB204 is full, so is there a seat?") == ("is", "there", "a", "seat")


# -- the cascade ----------------------------------------------------------------------------


def test_a_place_named_only_outside_the_goal_clause_gives_way_to_the_goal_clause() -> None:
    paper, sem = _pair()
    text = "Un coleg mă caută la CB204, dar mai întâi du-mă la radiator"
    assert paper.resolve(text, MID).node_id == 5  # Algorithm 1: the room it mentions
    r = sem.resolve(text, MID)
    assert r.node_id == 9 and r.reason == "goal clause 'du ma la radiator': node name 'radiator'"
    assert r.instruction == text and r.step == 2
    # The goal clause goes through the whole semantic cascade, the step included.
    text = "A colleague waits in CB204, but first take me to the ladies toilet"
    r = sem.resolve(text, MID)
    assert r.node_id == 4 and r.method == "L3a_semantic" and r.reason.startswith("goal clause ")


def test_a_goal_clause_that_cannot_be_resolved_escalates() -> None:
    paper, sem = _pair()
    text = "Un coleg e la CB204, dar eu vreau la cantină"  # the building has no canteen
    assert paper.resolve(text, MID).node_id == 5
    r = sem.resolve(text, MID)
    assert r.escalated and r.reason.startswith("mentioned: node name 'cb204' is outside")


def test_a_place_named_inside_the_goal_clause_is_kept() -> None:
    paper, sem = _pair()
    text = "I was lost, but now take me to CB204"
    assert paper.resolve(text, MID).node_id == sem.resolve(text, MID).node_id == 5


def test_an_attribute_answer_of_another_class_than_the_one_asked_for_escalates() -> None:
    paper, sem = _pair()
    text = "go to the potted plant on the north side"  # `side: north` is the north window's
    p = paper.resolve(text, MID)
    assert p.step == 4 and "window_north" in p.reason
    # Five plants, two of them in the north area: no one stands out, so it escalates.
    assert sem.resolve(text, MID).reason.startswith("class_conflict: ")
    # A class named as where the other is ("along the window") is not what is asked for: the
    # asked class's only instance answers, or the instance nearest to the named place.
    chair = sem.resolve("the chair along the north window", MID)
    assert chair.node_id == 15 and chair.reason.startswith("asked class 'chair': its only")
    assert chair.method == "L3a_semantic" and chair.step == 7
    for toilet, lab in (("men's", 8), ("women's", 5)):
        r = sem.resolve(f"the lab next to the {toilet} toilet", MID)
        assert r.node_id == lab and "is nearest to node" in r.reason, toilet
    # Named in another clause than the goal, a place does not place the goal.
    text = "It's way too hot next to the radiator, take me to the window that opens"
    assert sem.resolve(text, MID).node_id != 19


def test_a_class_named_with_a_possessive_escalates() -> None:
    paper, sem = _pair()
    assert paper.resolve("go to my chair", MID).step == 5  # FIIR has one chair
    r = sem.resolve("go to my chair", MID)
    assert r.escalated and r.reason.startswith("vague_possessive: ") and "'my chair'" in r.reason
    assert step().decide("I need my toilet", MID).reason.startswith("vague_possessive: ")
    ro = step()
    ro.languages = frozenset({"en", "ro"})  # as the benchmark measures Romanian
    assert ro.decide("du-ma la toaleta mea", MID).reason.startswith("vague_possessive: ")


def test_the_step_scores_the_goal_clause_when_a_place_is_named_outside_it() -> None:
    v = step(threshold=0.4).decide("by the window it is freezing, take me somewhere warm", MID)
    assert v.node_id == 9 and v.info["target"] == "class:radiator"


def test_a_class_placed_by_another_class_is_not_given_to_its_nearest_instance() -> None:
    v = step(threshold=0.3, margin=0.0).decide("toilet toilet beside the window", MID)
    assert v.node_id is None and v.reason.startswith("semantic_relational: class:restroom")


def test_a_class_with_a_feature_the_map_never_mentions_escalates() -> None:
    v = step().decide("toilet with golden taps", MID)
    assert v.node_id is None and v.reason.startswith("unknown_place: no 'toilet with golden'")


# -- rooms ----------------------------------------------------------------------------------


def test_a_bare_room_number_is_that_room_when_one_room_has_it() -> None:
    paper, sem = _pair()
    assert paper.resolve("bring these samples to lab 202", MID).escalated
    r = sem.resolve("bring these samples to lab 202", MID)
    assert r.node_id == 8 and r.reason.startswith("spelled 'bring these samples to lab cb202'")
    # A number no room has is still a place the map lacks.
    assert sem.resolve("take me to lab 207", MID).reason.endswith("207 not on the map")


def test_a_room_with_two_doors_named_alone_goes_to_its_nearest_door() -> None:
    paper, sem = _pair()
    p = paper.resolve("where is lab CB203", MID)
    assert p.escalated and p.reason.startswith("ambiguous_step4: lab_cb203_entrance")
    near = Pose(16.0, 1.0, 0.0)
    r = sem.resolve("where is lab CB203", near)
    doors = {p.nearest_node_id: p for p in default_env().pois if "cb203" in p.obj_id}
    nearest = min(doors, key=lambda n: (doors[n].x - near.x) ** 2 + (doors[n].y - near.y) ** 2)
    assert r.node_id == nearest and r.step == 4 and "one room" in r.reason
    # Anything else said about the room ("the side door") is not for the nearest door to settle
    # (a role is: "the back door" is its exit, tests/test_semantic_round5c.py).
    assert sem.resolve("the side door of CB203", near).node_id is None
    assert sem.resolve("where is lab CB203", None).node_id is None  # no pose, no nearest
