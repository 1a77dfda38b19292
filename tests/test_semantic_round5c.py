"""The semantic cascade's round-5c rules, each from a cause of the abstentions recurring across
the eight development sets: a room's back door is its exit side and its main or front door its
entrance; a state negated after "keep" ("can't keep walking") or by "shuts"; a negated room
part is that part by its role; a seat asked beside a class of several instances is the one
nearest an instance of it ("sit by the window"); a negation's rest pointing back at the
negated room ("its main entrance") asks for that room's part; a room number said digit by digit
("two-oh-three") is that room; "exit" said of a named room is its part, not the emergency exits;
a state in a relative clause ("the window that doesn't close") says which place is meant.

Instructions of their own, not the evaluation sets' (those are scored by the benchmark).
"""

from __future__ import annotations

from tests.test_semantic import MID
from tests.test_semantic_clauses import _pair


def test_a_back_door_is_the_exit_side_and_a_main_or_front_door_the_entrance() -> None:
    _, sem = _pair()
    # The robot at MID is nearer CB203's entrance (22): the back door is the exit (23).
    assert sem.resolve("the rear door of CB203", MID).node_id == 23
    assert sem.resolve("usa din spate a salii CB203", MID).node_id == 23
    assert sem.resolve("the front door of CB203", MID).node_id == 22


def test_a_negated_room_part_is_that_part_by_its_role() -> None:
    _, sem = _pair()
    s = sem.semantic
    assert s is not None
    assert s.part_named(("use", "the", "back", "door", "of", "cb203")) == 23
    assert s.part_named(("the", "front", "door", "of", "cb203")) == 22
    assert s.part_named(("the", "back", "door")) is None  # no room: not a part of one


def test_a_rest_pointing_back_at_the_negated_room_asks_for_its_part() -> None:
    _, sem = _pair()
    r = sem.resolve("Don't take the rear door of CB203, take me to its front door", MID)
    assert r.node_id == 22 and r.forbidden_nodes == (23,)  # the rear door it negated
    r = sem.resolve("don't use the CB203 entrance, go to its exit", MID)
    assert r.node_id == 23


def test_a_state_after_keep_or_of_a_thing_that_never_shuts_excludes_no_place() -> None:
    from sasctl.resolve import negation
    from sasctl.resolve.semantic.negscope import excludes_nothing

    for text in ("my back hurts and I can't keep walking", "a window that never shuts"):
        neg = negation.analyse(text)
        assert neg is not None and excludes_nothing(neg) is not None, text
    # An object after the verb still makes it an exclusion.
    neg = negation.analyse("don't keep the window open")
    assert neg is not None and excludes_nothing(neg) is None


def test_a_seat_beside_a_class_of_several_instances_is_the_seat_nearest_one() -> None:
    _, sem = _pair()
    # Two windows, two seats: the chair is 0.4 m from the north window, the radiator 2.4 m
    # from the south one.
    r = sem.resolve("somewhere I can sit down by the window, please", MID)
    assert r.node_id == 15 and "beside a window" in r.reason
    s = sem.semantic
    assert s is not None
    # A class asked by name is placed by the other rules, not this one.
    words = "the plant by the window".split()
    assert s._beside_class(words, s.asked_classes("the plant by the window"), frozenset()) is None


def test_a_room_number_said_digit_by_digit_is_that_room() -> None:
    from sasctl.resolve.semantic.spelling import spoken_digits

    assert spoken_digits("lab two oh three".split()) == ["lab", "203"]
    assert spoken_digits("the one that opens".split()) == ["the", "one", "that", "opens"]
    _, sem = _pair()
    assert sem.resolve("take me to room two-zero-four", MID).node_id == 5


def test_exit_said_of_a_named_room_is_its_part_not_the_emergency_exits() -> None:
    _, sem = _pair()
    # Step 4 finds CB203's exit side; "exit" also names the emergency-exit class, which the
    # class-conflict guard took for what was asked (and then answered the hall's entrance).
    assert sem.resolve("the exit-side door of CB203, please", MID).node_id == 23
    s = sem.semantic
    assert s is not None
    assert s.class_conflict("the exit side of cb203", frozenset({"laboratory"})) is None
    # Without a room named, "exit" is the class.
    assert s.class_conflict("the exit side", frozenset({"laboratory"})) == "emergency_exit"


def test_a_state_in_a_relative_clause_says_which_place_not_that_it_is_dismissed() -> None:
    _, sem = _pair()
    # window_south's description: "does not close properly".
    assert sem.resolve("the window which won't shut properly", MID).node_id == 19
    # Said of the place outright, the state still dismisses it (main's rule).
    assert sem.resolve("the chair isn't comfortable", MID).node_id is None
