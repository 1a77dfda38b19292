"""The semantic cascade's round-6 rules, each from a cause of the misses recurring across the
twelve development sets: a negation's rest saying only "the other one"; negated perceiving
verbs and Romanian intensifiers ("nu mai pot") that exclude no place; "I'll" starting a
request and what is put off ("later") as background; a stop word with two letters swapped; a
POI rivalling the named class only by its description's words about it; a negated compass area
of a class; the asked class's instance named by a value; another object at a landmark room's
node; the value words "leave" and "powder"; a masked rest of bare prepositions.

Instructions of their own, not the evaluation sets' (those are scored by the benchmark).
"""

from __future__ import annotations

from sasctl.env import default_env
from sasctl.resolve import negation
from sasctl.resolve.semantic.areas import excluded_by_area
from sasctl.resolve.semantic.negscope import kind_of
from sasctl.resolve.semantic.other import only_other, other_class
from sasctl.resolve.semantic.spelling import respelled
from tests.test_semantic import MID
from tests.test_semantic_clauses import _pair


def test_the_other_one_is_the_negated_instances_sibling() -> None:
    _, sem = _pair()
    r = sem.resolve("not the ladies' room, the other one", MID)
    assert r.node_id == 0 and r.forbidden_nodes == (4,)
    assert sem.resolve("nu la toaleta femeilor, la cealalta", MID).node_id == 0
    # Every plant negated: no other one is left, so nothing is known to answer.
    assert sem.resolve("not the plant, the other one", MID).reason == "negation"
    assert only_other("the other one".split()) and only_other("la cealalta".split())
    assert not only_other("the other toilet".split()) and not only_other("one".split())
    env = default_env()
    assert other_class(env, frozenset({4})) == "restroom"
    assert other_class(env, frozenset({13, 14, 19, 20, 21})) is None  # node 14: two classes


def _marker(text: str) -> negation.Marker:
    neg = negation.analyse(text)
    assert neg is not None
    return neg.found[0]


def test_perceiving_verbs_and_romanian_intensifiers_exclude_no_place() -> None:
    _, sem = _pair()
    assert kind_of(_marker("I can't feel my toes")) == "state"
    assert kind_of(_marker("mi-e frig de nu mai pot")) == "state"
    assert kind_of(_marker("nu mai pot de oboseala")) == "state"
    assert kind_of(_marker("nu mai pot sa ajung la toaleta")) is None  # a verb of its own
    assert sem.resolve("I haven't seen daylight for hours", MID).node_id in (14, 19, 20)
    assert sem.resolve("I can't feel my toes", MID).node_id in (9, 15)
    assert sem.resolve("mi-e frig de nu mai pot", MID).node_id == 9
    # A perceived place is named: the negation may exclude it, and escalates.
    assert sem.resolve("I can't see the window", MID).reason == "negation"


def test_a_request_opened_by_ill_after_a_background_clause() -> None:
    _, sem = _pair()
    r = sem.resolve("After the lecture in CB204 I'll need the toilet", MID)
    assert r.node_id in (0, 4) and r.reason.startswith("goal clause")


def test_a_stop_word_with_two_letters_swapped_is_read_as_it() -> None:
    assert respelled(["where", "is", "teh", "toilet"], set(), ["toilet"]) == "where is the toilet"
    assert respelled(["the", "toilet"], set(), ["toilet"]) is None


def test_a_poi_describing_the_named_class_is_no_rival_of_it() -> None:
    _, sem = _pair()
    # CB204's lab is "near toilets": it rivalled the restroom class on its own words.
    r = sem.resolve("where are the toilets?", MID)
    assert r.node_id in (0, 4) and r.method == "L3a_semantic"
    # Naming the lab's room keeps it a rival (the instruction is about it too).
    assert sem.resolve("is there a room near the toilets", MID).node_id != 0


def test_a_negated_compass_area_excludes_that_areas_instances() -> None:
    _, sem = _pair()
    r = sem.resolve("any plant, but not the ones on the north side", MID)
    assert r.node_id in (19, 20, 21) and set(r.forbidden_nodes) == {13, 14}
    env = default_env()
    words = "the ones on the south wall".split()
    assert excluded_by_area(env.pois, words, frozenset({"potted plant"})) == {19, 20, 21}
    # A rank names one instance (read by name elsewhere); two classes: which is unknown.
    assert not excluded_by_area(env.pois, "the middle one".split(), frozenset({"potted plant"}))
    assert not excluded_by_area(env.pois, words, frozenset({"potted plant", "window"}))


def test_the_asked_class_instance_named_by_a_value() -> None:
    _, sem = _pair()
    r = sem.resolve("the men's restroom next to CB202", MID)
    assert r.node_id == 0 and r.method == "L3a_semantic"
    assert sem.resolve("toaleta femeilor de dupa CB204", MID).node_id == 4


def test_another_object_at_a_landmark_rooms_node_is_an_answer() -> None:
    _, sem = _pair()
    # the extinguisher ("the red thing": margin 0.111 on the fp32 graph, 0.087
    # with int8 compute, round 6)
    assert sem.resolve("the red object next to CB202", MID).node_id == 8
    # The landmark itself never is.
    assert sem.resolve("the lab next to CB202", MID).node_id is None


def test_leave_names_the_exit_and_powder_the_womens_room() -> None:
    _, sem = _pair()
    assert sem.resolve("the door people leave the hall by", MID).node_id == 2
    assert sem.resolve("I'd like the powder room", MID).node_id == 4
    # "leave" masked with the hall exit's name leaves "through the": no second place.
    assert sem.resolve("I want to leave through the hall exit", MID).node_id == 2


def test_where_the_answer_is_said_to_be_is_no_second_place() -> None:
    _, sem = _pair()
    # Glossed "radiator on the wall southern": the radiator's own "South wall".
    assert sem.resolve("caloriferul de pe peretele sudic", MID).node_id == 9
    s = sem.semantic
    assert s is not None
    assert s.guard_text("radiator on the wall of south", 9) is None


def test_a_seat_by_a_window_is_the_chair_beside_one() -> None:
    _, sem = _pair()
    r = sem.resolve("I need a seat by the window", MID)
    assert r.node_id == 15 and "beside a window" in r.reason


def test_a_class_the_speaker_has_in_a_room_is_that_room() -> None:
    _, sem = _pair()
    assert sem.resolve("I have a class in CB202 in ten minutes", MID).node_id == 8
    # A class that ended there is whose the room was: the rest is what is asked.
    r = sem.resolve("my class in CB202 just ended, I need some fresh air", MID)
    assert r.node_id == 14


def test_what_is_over_is_background() -> None:
    from sasctl.resolve.semantic.clauses import clauses

    assert [c.background for c in clauses("the seminar is over, I just want to go home")] == [
        True,
        False,
    ]
    assert not clauses("take me over to the radiator")[0].background
    _, sem = _pair()
    assert sem.resolve("the seminar is over, I just want to go home", MID).node_id in (1, 2)


def test_the_glossary_reads_everyday_romanian_plurals_and_words() -> None:
    _, sem = _pair()
    s = sem.semantic
    assert s is not None
    assert s.english("unde e o chiuveta")[0] == "where is a sink"
    assert s.english("am baut doua cafele")[0] == "i have drunk two coffees"
    assert sem.resolve("unde e o chiuveta", MID).node_id in (0, 4)


def test_a_class_named_outside_the_goal_clause_conflicts_with_nothing() -> None:
    _, sem = _pair()
    r = sem.resolve("the plants were being watered, so just take me to CB204", MID)
    assert r.node_id == 5
    # Named in the goal clause itself, the class still conflicts.
    assert sem.resolve("take me to the plant at CB204", MID).node_id != 5


def test_a_room_number_said_in_romanian_digits_and_meet_as_a_request() -> None:
    from sasctl.resolve.semantic.spelling import spoken_digits

    assert spoken_digits("sala doi zero trei".split()) == ["sala", "203"]
    assert spoken_digits("doua cafele".split()) == ["doua", "cafele"]
    _, sem = _pair()
    assert sem.resolve("laboratorul doi zero doi", MID).node_id == 8
    r = sem.resolve("the parcel is for CB204 but the driver asked me to meet at the hall exit", MID)
    assert r.node_id == 2
