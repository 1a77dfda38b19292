"""The semantic cascade's round-5 rules: negations that exclude no place, a dash ending a
negation's scope, numbered rooms named without a number, instances placed by their descriptions.

Instructions of their own, not the evaluation sets' (those are scored by the benchmark).
"""

from __future__ import annotations

from sasctl.env import default_env
from sasctl.resolve import negation
from sasctl.resolve.semantic.negscope import excludes_nothing, kind_of
from sasctl.resolve.semantic.placement import asked, place
from sasctl.resolve.semantic.rooms import definite, numbered_classes
from tests.test_semantic import MID, step
from tests.test_semantic_clauses import _pair


def _chosen(
    text: str, d: list[frozenset[str]], rooms: list[str], plural: bool
) -> tuple[int, ...] | None:
    got = place(text.split(), d, rooms, plural)
    return None if got is None else got.chosen


def _scope(text: str) -> tuple[str, ...]:
    neg = negation.analyse(text)
    assert neg is not None
    return neg.found[0].scope


def _kinds(text: str) -> list[str | None]:
    neg = negation.analyse(text)
    assert neg is not None
    return [kind_of(m) for m in neg.found]


# -- negation: scope, remainder ------------------------------------------------------------------


def test_a_dash_ends_a_negation_scope_and_the_remainder_starts_with_a_word() -> None:
    for dash in ("—", "–", "-"):
        neg = negation.analyse(f"Not the radiator {dash} the chair please")
        assert neg is not None and neg.found[0].scope == ("the", "radiator")
        assert negation.remainder(f"Not the radiator {dash} the chair please") == "the chair please"
    assert negation.remainder("not the chair; take me to the radiator") == "take me to the radiator"
    assert negation.remainder("Not the chair, take me to the radiator") == "take me to the radiator"
    # A hyphen inside a word is no dash.
    assert _scope("not the north-east plant") == (
        "the",
        "north",
        "east",
        "plant",
    )


def test_a_negated_state_or_verb_of_finding_excludes_no__chosen() -> None:
    assert _kinds("my legs hurt, I can't stand any longer") == ["state"]
    assert _kinds("the one that doesn't open") == ["state"]
    reminder = negation.analyse("don't forget to bring me to the lab")  # two markers
    assert reminder is not None and excludes_nothing(reminder) == ()
    assert _kinds("nu uita sa ma duci la laborator") == ["affirming"]
    assert _kinds("I can't find the toilet") == ["affirming"]
    assert _kinds("nu mai pot sta in picioare") == ["state"]
    # An object after a state verb, a place after "not", "never mind": exclusions.
    assert _kinds("I can't stand the noise") == [None]
    assert _kinds("not the radiator") == [None]
    assert _kinds("never mind the chair") == [None]
    neg = negation.analyse("I can't stand any longer, but not the radiator")
    assert neg is not None and excludes_nothing(neg) is None


def test_the_cascade_resolves_an_instruction_whose_negation_excludes_no__chosen() -> None:
    paper, sem = _pair()
    text = "I can't stand up any more, my legs are killing me"
    assert paper.resolve(text, MID).escalated  # Algorithm 1 escalates every marker
    r = sem.resolve(text, MID)
    assert r.node_id in (9, 15) and "excludes no place" in r.reason
    assert r.negation_markers and r.rewrites[0] == "negation_remainder"
    # A state whose scope names a place is an exclusion, and nothing else is asked: escalate.
    assert sem.resolve("I can't stay in CB204", MID).escalated
    assert sem.resolve("never mind the fire extinguisher", MID).escalated


def test_a_no_opening_a_clause_answers_and_excludes_nothing() -> None:
    neg = negation.analyse("no, not the chair, take me to the radiator")
    assert neg is not None and [m.interjection for m in neg.found] == [True, False]
    assert negation.remainder("no, not the chair, take me to the radiator") == (
        "take me to the radiator"
    )
    # "no" negating words, or ending the instruction, is no interjection.
    no = negation.analyse("no toilets please")
    assert no is not None and not no.found[0].interjection
    assert negation.remainder("take me to the toilet, no") is None
    _, sem = _pair()
    assert (
        sem.resolve("no, not the women's toilet, take me to the other restroom", MID).node_id == 0
    )


def test_a_negated_name_is_not_read_by_meaning_and_a_rest_pointing_back_escalates() -> None:
    _, sem = _pair()
    assert sem.resolve("Nu la CB203, ci la CB202", MID).node_id == 8  # "la cb203": CB203
    # The model reads "cb203" as CB202; only CB203's nodes are excluded.
    r = sem.resolve("not CB203, the lab next to the men's restroom", MID)
    assert r.node_id == 8
    # A rest pointing back at the negated room with no part of it to ask for is unknown.
    assert sem.resolve("not CB203, take me to its neighbour", MID).escalated


# -- numbered rooms ------------------------------------------------------------------------------


def test_a_class_of_numbered_rooms_named_without_a_number_is_not_the_nearest() -> None:
    env = default_env()
    assert numbered_classes(env) == frozenset({"laboratory"})
    labs = frozenset({"laboratory"})

    def named(text: str) -> str | None:
        words = text.split()
        return definite(
            words, [(words.index("lab"), words.index("lab") + 1, ("laboratory",))], labs
        )

    assert named("take the lab") == named("the manufacturing lab") == "laboratory"
    assert named("to the nearest lab") is named("go to lab") is named("a lab") is None
    _, sem = _pair()
    r = sem.resolve("take me to the lab", MID)
    assert r.escalated and "semantic_which" in r.reason
    assert sem.resolve("I am late for my lecture", MID).node_id in (5, 8, 22, 23)


# -- placement ---------------------------------------------------------------------------------


def test_placement_reads_areas_and_ranks_from_the_descriptions() -> None:
    assert asked("the plant furthest east on the south wall".split()) == (("south",), "easternmost")
    assert asked("the north east corner".split()) == (("north", "east"), None)
    d = [
        frozenset("south wall easternmost plant".split()),
        frozenset("south wall middle plant".split()),
        frozenset("north area easternmost plant".split()),
    ]
    rooms = ["", "", ""]
    assert _chosen("the middle one on the south wall", d, rooms, False) == (1,)
    assert _chosen("the plants on the south wall", d, rooms, True) == (0, 1)
    assert _chosen("the plant on the south wall", d, rooms, False) is None  # which one?
    assert _chosen("the plant in the north east corner", d, rooms, False) == (2,)
    assert _chosen("the westernmost plant", d, rooms, False) == ()  # nobody says so: escalate
    assert _chosen("the easternmost plant", d, rooms, False) == ()  # two say so: escalate
    assert _chosen("the easternmost plant on the south wall", d, rooms, False) == (0,)
    assert _chosen("a plant", d, rooms, False) is None
    # Two instances of one room: either is the room.
    two = [frozenset({"east"}), frozenset({"east"}), frozenset({"west"})]
    assert _chosen("the east lab", two, ["cb3", "cb3", "cb4"], False) == (0, 1)


def test_the_cascade_answers_an_instance_placed_where_steps_2_to_4_found_another_class() -> None:
    paper, sem = _pair()
    text = "the plant in the south-west of the south wall cluster, the westernmost one"
    r = sem.resolve(text, MID)
    assert r.node_id == 19 and r.rewrites == ("asked_class",)
    assert paper.resolve("the plants along the south wall", MID).node_id == 19  # the window's
    r = sem.resolve("the plants along the south wall", MID)
    assert r.node_id in (19, 20, 21) and "placed by 'south'" in r.reason
    assert sem.resolve("the lab at the east end", MID).node_id in (22, 23)


# -- distractors ---------------------------------------------------------------------------------


def test_a_place_said_of_a_person_is_an_origin_and_set_aside() -> None:
    _, sem = _pair()
    s = step()
    assert s.landmark("the lab technician in CB204 needs a seat", 5) == "technician in"
    assert s.is_origin("technician in") and not s.is_origin("near")
    assert s.without_landmark("the cleaner in CB204 wants a seat", 5) == "the cleaner wants a seat"
    r = sem.resolve("the professor in CB204 asked me to bring him a fire extinguisher", MID)
    assert r.node_id == 8  # "him" qualifies no extinguisher
    # "at" is where to meet, not whose.
    assert sem.resolve("meet my group at the hall entrance", MID).node_id == 1


def test_the_guard_reads_the_goal_clause_that_names_the_answer() -> None:
    _, sem = _pair()
    r = sem.resolve("the chair is taken, so I will sit on the radiator", MID)
    assert r.node_id == 9 and r.method == "L3a_deterministic"
    # One clause naming two places still escalates.
    assert sem.resolve("I was at the radiator, now I need the loo", MID).node_id in (None, 0, 4)


def test_a_place_someone_starts_from_is_set_aside_and_a_need_is_not_of_its_kind() -> None:
    paper, sem = _pair()
    text = "we are coming from CB204, bring us to CB202"
    assert paper.resolve(text, MID).escalated  # Step 2: two names
    r = sem.resolve(text, MID)
    assert r.node_id == 8 and r.rewrites[0] == "landmark_set_aside"
    # From the lab, a need the model reads as a lab's is no answer.
    r = sem.resolve("coming out of CB204 I need to attend my lecture", MID)
    assert r.node_id not in (5, 8, 22, 23)


def test_a_room_named_outside_the_goal_clause_is_an_aside_unless_the_goal_asks_nothing() -> None:
    _, sem = _pair()
    step_ = sem.semantic
    assert step_ is not None
    assert step_.focus("I have a parcel for CB204 but I need a seat first") == "i need a seat first"
    # "show me where that is now" asks nothing of its own: the whole is read.
    text = "after the seminar in CB204 I want to warm up, so show me where that is now"
    assert step_.focus(text).startswith("after the seminar")


def test_a_negation_whose_rest_states_a_need_resolves_it() -> None:
    _, sem = _pair()
    r = sem.resolve("not the window, I'm freezing", MID)
    assert r.node_id == 9 and r.forbidden_nodes == (14, 19)
    # "it" is the negated thing: "it's too hot" says why not the radiator, not what is wanted.
    assert sem.resolve("not the radiator, it's too hot", MID).escalated
    assert sem.resolve("forget the chair, I'm frozen", MID).node_id == 9
    # "I'm" alone, or an imperative, states nothing: escalate.
    assert sem.resolve("I'm not looking for the extinguisher, relax", MID).escalated


def test_another_of_the_class_named_is_not_the_place_named() -> None:
    paper, sem = _pair()
    text = "the lab CB202 is full, is there another lab?"
    assert paper.resolve(text, MID).node_id == 8
    r = sem.resolve(text, MID)
    assert r.escalated and r.reason.startswith("another: ")


def test_an_asked_class_beside_a_single_instance_is_the_one_nearest_it() -> None:
    _, sem = _pair()
    r = sem.resolve("the window near the chair", MID)
    assert r.node_id == 14 and "nearest to node 15" in r.reason


def test_a_match_stating_the_opposite_heat_or_cold_is_set_aside() -> None:
    from sasctl.resolve.semantic.words import polarity_clash

    assert polarity_clash("this hallway is freezing", "it is hot in this corridor")
    assert not polarity_clash("i am cold", "somewhere warm")  # the remedy, not the opposite
    assert not polarity_clash("it is boiling", "it is hot in this corridor")
    assert polarity_clash("somewhere i can cool down", "warm up")  # the remedies' poles too
    assert not polarity_clash("it is too hot, i want to cool down", "cool down, it is too hot")
    _, sem = _pair()
    r = sem.resolve("the corridor is freezing today", MID)
    assert r.node_id in (None, 9)  # never the window that opens


def test_where_the_speaker_is_and_a_body_part_place_nothing() -> None:
    _, sem = _pair()
    assert sem.resolve("is there a toilet on this floor?", MID).node_id in (0, 4)
    assert "semantic_qualifier" not in sem.resolve("my back is sore", MID).reason
    r = sem.resolve("my back is sore, I need a seat", MID)
    assert r.node_id in (9, 15)


def test_a_negated_place_the_building_lacks_excludes_nothing() -> None:
    _, sem = _pair()
    r = sem.resolve("forget the cafeteria, I need a seat", MID)
    assert r.node_id in (9, 15) and "excludes no place of the map" in r.reason


def test_what_a_negation_leaves_names_the_other_instance_by_its_value() -> None:
    _, sem = _pair()
    assert sem.resolve("not the gents, I'm a woman", MID).node_id == 4


def test_a_clause_about_the_negated_thing_is_not_what_is_asked() -> None:
    from sasctl.resolve.semantic.clauses import without_its

    assert without_its("i want to sit, but, it s too hot") == "i want to sit"
    assert without_its("it s too hot") == "it s too hot"  # nothing else: kept
    _, sem = _pair()
    r = sem.resolve("I'd like a seat, just not the radiator, it's too warm", MID)
    assert r.node_id == 15


def test_a_command_to_the_robot_is_no_place() -> None:
    _, sem = _pair()
    for text in ("stop", "come here please", "wait here", "vino aici"):
        r = sem.resolve(text, MID)
        assert r.escalated and "semantic_control" in r.reason, text
    assert sem.resolve("wait here, I need the toilet", MID).node_id in (0, 4)
