"""The semantic cascade's round-5b rules, each from a cause of the errors holdouts 4 and 4b
showed when scored once: a room's part asked by its role, a room named as where the speaker
was, a heat or cold state matched by a phrase about neither, a command to wait after a
negation, a digest example's stricter margin, a room set aside and then echoed by the model.

Instructions of their own, not the evaluation sets' (those are scored by the benchmark).
"""

from __future__ import annotations

import pytest

from sasctl.resolve.semantic import step as step_module
from sasctl.resolve.semantic.words import CONTROL, says_temperature
from tests.test_semantic import MID
from tests.test_semantic_clauses import _pair


def test_a_room_part_asked_by_its_role_is_that_part_not_the_nearest() -> None:
    _, sem = _pair()
    # Step 4 ties CB203's two parts; "iese" (goes out) asks for its exit (node 23), while the
    # part nearest the robot is the entrance (22).
    r = sem.resolve("pe unde se iese din CB203", MID)
    assert r.node_id == 23 and r.rewrites == ("one_room",)


def test_a_room_named_as_where_the_speaker_was_gets_no_nearest_part() -> None:
    _, sem = _pair()
    for text in (
        "I just came out of CB203 and I feel dizzy",
        "I just walked out of CB203 and need some water",
    ):
        r = sem.resolve(text, MID)
        assert r.node_id not in (22, 23), text


def test_a_negation_rest_asking_for_a_room_part_is_that_part_of_the_negated_room() -> None:
    _, sem = _pair()
    r = sem.resolve("not the exit of CB203, the entrance side", MID)
    assert r.node_id == 22 and 22 not in r.forbidden_nodes and 23 in r.forbidden_nodes
    s = sem.semantic
    assert s is not None
    assert s.part_of_room("the exit side", [("the", "entrance", "of", "cb203")]) == "lab_cb203_exit"
    # A rest naming a place of its own is left as it is.
    assert s.part_of_room("the hall exit", [("the", "entrance", "of", "cb203")]) is None


def test_a_heat_or_cold_state_matched_by_a_phrase_about_neither_must_clear_the_margin() -> None:
    assert says_temperature("brr my teeth chatter") and says_temperature("it s like an oven")
    _, sem = _pair()
    r = sem.resolve("my teeth chatter", MID)  # the model's best is the restroom, at ~0.6
    assert r.escalated and "semantic_temperature" in r.reason
    # A temperature word the target's phrase shares still answers.
    assert sem.resolve("brr, I'm shivering all over", MID).node_id == 9


def test_a_command_to_wait_after_a_negation_escalates() -> None:
    assert CONTROL.match("just wait here") and CONTROL.match("ok wait here")
    _, sem = _pair()
    r = sem.resolve("no chair, no window, just wait here", MID)
    assert r.escalated


def test_a_digest_example_needs_the_stricter_margin(monkeypatch: pytest.MonkeyPatch) -> None:
    _, sem = _pair()
    s = sem.semantic
    assert s is not None
    # A vague question lands nearest the promoted example "Take me somewhere I can sit and
    # relax" (example:5) by about 0.13 over the runner-up: enough for the plain margin, not
    # for the example's. (The int8-compute graph, round 6, put "where can people relax around
    # here?" 0.164 ahead; this wording is where the fp32 graph put that one.)
    text = "where could people relax around here?"
    strict = s.decide(text, MID)
    assert strict.node_id is None and strict.reason.startswith("example_margin: example:5")
    monkeypatch.setattr(step_module, "EXAMPLE_EXTRA_MARGIN", 0.0)
    free = s.decide(text, MID)
    assert free.node_id == 9 and free.info["target"] == "example:5"


def test_a_room_set_aside_then_echoed_by_the_model_escalates() -> None:
    _, sem = _pair()
    s = sem.semantic
    assert s is not None
    # "class in" sets CB202 aside as a landmark; the rest reads as "a lab", and the model's
    # nearest lab is CB203's: an echo of the room named, not another destination.
    r = sem.resolve("my chemistry class in CB202 starts soon", MID)
    assert r.escalated
    assert s.echoes_room("class:laboratory", 8) and not s.echoes_room("class:restroom", 8)


def test_a_place_where_a_person_sits_or_stands_is_an_origin() -> None:
    _, sem = _pair()
    s = sem.semantic
    assert s is not None
    text = "a guy sitting on the radiator told me the chair is free, take me there"
    assert s.landmark(text, 9) == "guy sitting on" and s.is_origin("guy sitting on")
    assert s.without_landmark(text, 9) == "a guy told me the chair is free take me there"
    assert sem.resolve(text, MID).node_id != 9  # never the radiator, where he sat
