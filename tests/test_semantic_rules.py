"""The semantic cascade's round-4 rules: Romanian glossed into English, what a negation leaves,
a rival of the same kind, the class asked for, where a place is said to be.

Instructions of their own, not the evaluation sets' (those are scored by the benchmark).
"""

from __future__ import annotations

import pytest

from sasctl.errors import EnvError
from sasctl.resolve.semantic.glossary import english_words, glossary_ro, parse
from sasctl.resolve.semantic.words import language
from tests.test_semantic import MID, step
from tests.test_semantic_clauses import _pair

# -- Romanian: the glossary ---------------------------------------------------------------------


def test_the_glossary_glosses_phrases_words_and_articles_and_keeps_punctuation() -> None:
    g = glossary_ro()
    gloss, unknown = g.gloss("Mă dor picioarele, vreau un loc unde să stau", english_words())
    assert gloss == "my feet hurt, i want a place where to stay" and unknown == ()
    assert g.gloss("du-mă la caloriferul", english_words())[0] == "take me to radiator"
    # Diacritics optional; a map word passes through; a word nobody knows refuses the gloss.
    assert g.gloss("du ma la cb204", {"cb204"})[0] == "take me to cb204"
    assert g.gloss("vreau la domnul Ionescu", english_words()) == (None, ("ionescu",))


def test_a_glossary_that_glosses_one_word_twice_or_not_as_text_is_refused() -> None:
    with pytest.raises(EnvError, match=r"g\.yaml: words: 'ușa' glossed twice"):
        parse("words:\n  ușă: door\n  ușa: the door\n".encode(), "g.yaml")
    with pytest.raises(EnvError, match=r"g\.yaml: words: 'pe': expected text"):
        parse(b"words:\n  pe: on\n", "g.yaml")  # YAML reads a bare `on` as true
    with pytest.raises(EnvError, match="expected the mappings phrases: and words:"):
        parse(b"verbs: {}\n", "g.yaml")


def test_romanian_resolves_through_its_english_gloss_and_unknown_words_escalate() -> None:
    paper, sem = _pair()
    text = "mi-e frig, unde pot sa ma incalzesc"
    assert paper.resolve(text, MID).escalated
    r = sem.resolve(text, MID)
    assert r.node_id == 9 and r.method == "L3a_semantic" and r.reason.startswith("ro gloss ")
    assert r.instruction == text
    lacks = sem.resolve("vreau sa merg la domnul Ionescu", MID)
    assert lacks.escalated and "ro words the glossary lacks: ionescu" in lacks.reason
    # No Romanian function word, but Romanian words the glossary knows: Romanian.
    assert language("miroase a fum") == "en" and step().language_of("miroase a fum") == "ro"
    assert sem.resolve("miroase a fum", MID).node_id == 8


# -- negation: what it leaves ---------------------------------------------------------------------


def test_an_instance_named_apart_is_what_a_negation_excludes() -> None:
    _, sem = _pair()
    r = sem.resolve("nu la toaleta barbatilor, vreau la toaleta femeilor", MID)
    assert r.node_id == 4 and r.negation_markers == ("nu",)
    assert sem.resolve("Not the hall entrance, the hall exit please", MID).node_id == 2


# -- the margin over another kind of place --------------------------------------------------------


def test_a_rival_of_the_same_class_is_not_ambiguity_and_a_named_instance_decides() -> None:
    _, sem = _pair()
    r = sem.resolve("I am a guy and I need a toilet", MID)
    assert r.node_id == 0 and r.semantic is not None
    hall = sem.resolve("I need to get to the hall doors", MID)
    assert hall.node_id in (1, 2)
    s = sem.semantic
    assert s is not None
    verdict = s.decide("I need to get to the hall doors", MID)
    if "group" in verdict.info:  # the two doors were rivals: the margin is over another class
        assert verdict.info["group"] == "class:emergency_exit"
        assert verdict.info["sibling"].startswith("poi:hall_")
        assert not verdict.info["runner_up"].startswith("poi:hall_")


# -- where it is said to be ---------------------------------------------------------------------


def test_a_direction_the_answer_does_not_have_escalates() -> None:
    _, sem = _pair()
    # The model reads "far west end" as CB203's "Eastern end"; the descriptions' words place
    # it first (round 5: CB204 is on the "West side"), and the direction check stays behind.
    r = sem.resolve("take me to the laboratory at the far west end", MID)
    assert r.node_id == 5 and "placed by 'west'" in r.reason
    s = step()
    assert s.direction_clash(["the", "north", "window"], 14) is None
    assert s.direction_clash(["nord"], 19) == "north is not where node 19 is"


def test_a_class_answer_by_the_nearest_ignores_no_qualifier() -> None:
    s = _pair()[1].semantic
    assert s is not None
    r = s.decide("I need to get to the manufacturing lab at the far end", MID)
    assert r.node_id is None and r.reason.startswith("semantic_qualifier: ")


def test_an_instance_named_outside_the_goal_clause_is_not_overruled_by_the_nearest() -> None:
    _, sem = _pair()
    r = sem.resolve("I have to wash my baby's hands, the women's restroom would be best", MID)
    assert r.node_id in (None, 4)


def test_a_step_4_answer_after_by_is_a_landmark() -> None:
    paper, sem = _pair()
    assert paper.resolve("the room by the men's toilet", MID).node_id == 0
    r = sem.resolve("the room by the men's toilet", MID)
    assert r.escalated and r.reason.startswith("landmark: ")


# -- one room, and the closest -------------------------------------------------------------------


def test_one_room_named_in_the_request_goes_to_its_part_nearest_the_robot() -> None:
    _, sem = _pair()
    assert sem.resolve("go to CB203 and wait there", MID).node_id == 22
    # The room outside the request is background; a word about which part decides nothing here.
    assert sem.resolve("after the seminar in CB203 I need to wash my hands", MID).node_id in (0, 4)
    assert sem.resolve("the rear door of CB203", MID).node_id != 22


def test_the_closest_is_which_instance_not_a_second_request() -> None:
    paper, sem = _pair()
    text = "Take me to the nearest plant"
    assert sem.resolve(text, MID).node_id == paper.resolve(text, MID).node_id == 19


def test_a_landmark_set_aside_leaves_the_request_and_near_means_nearest_to_it() -> None:
    paper, sem = _pair()
    text = "I came out of CB204 and need somewhere to sit"
    assert paper.resolve(text, MID).node_id == 5
    r = sem.resolve(text, MID)
    assert r.node_id in (9, 15) and r.reason.startswith("landmark 'out of' set aside")
    # "near": the answer must be the instance of its class nearest to the landmark.
    s = sem.semantic
    assert s is not None and s.near_landmark(8, 1) and not s.near_landmark(5, 1)


def test_a_word_one_slip_from_the_maps_vocabulary_is_read_as_it() -> None:
    _, sem = _pair()
    r = sem.resolve("i realy need the toylet", MID)
    assert r.node_id in (0, 4) and r.reason.startswith("spelled 'i really need the toilet'")
    s = sem.semantic
    assert s is not None and s.respelled("take me to the radiator") is None
    # An aversion is the step's to escalate: respelling must not hand it to Step 2.
    assert sem.resolve("I hate sitting on radiatrs", MID).escalated


def test_politeness_and_urgency_are_no_clause_and_no_second_request() -> None:
    from sasctl.resolve.semantic.clauses import clauses

    assert len(clauses("toilet please")) == 1
    _, sem = _pair()
    assert sem.resolve("take me to a toilet please, it's urgent", MID).node_id in (0, 4)


def test_a_rest_about_the_named_place_or_too_weak_is_no_second_request() -> None:
    _, sem = _pair()
    # Without "plants" the rest says "water them": about the plants, not a second place.
    r = sem.resolve("the plants look thirsty, I want to water them", MID)
    assert r.node_id in (13, 14, 19, 20, 21)
    # Without "window" and "north", "on the side" asks for nothing as strongly as an answer must.
    assert sem.resolve("the window on the north side", MID).node_id == 14


def test_a_step_answer_of_another_class_than_asked_is_where_the_asked_one_is() -> None:
    _, sem = _pair()
    # The model scores the chair; the plant asked for is the one nearest to it.
    r = sem.resolve("the plant near the black chair", MID)
    assert r.node_id == 14 and r.reason.startswith("asked class 'potted plant'")
    # Temporal words are not where-words: "first" does not block the nearest instance.
    text = "My friend waits by the window; I need the restroom first"
    assert sem.resolve(text, MID).node_id in (0, 4)


def test_a_gloss_is_never_glossed_again_and_batches_agree_with_one_by_one() -> None:
    _, sem = _pair()
    s = sem.semantic
    assert s is not None
    # "wc" and "radiator" gloss to themselves: no sign of Romanian, so the gloss reads English.
    assert not glossary_ro().knows("wc") and glossary_ro().knows("calorifer")
    texts = ["WC-ul de femei", "unde e toilet-ul, please?", "caloriferul", "mi-e frig"]
    one = [sem.resolve(t, MID) for t in texts]
    assert [(r.node_id, r.reason) for r in sem.resolve_all(texts, MID)] == [
        (r.node_id, r.reason) for r in one
    ]


def test_near_after_a_request_is_the_destination_and_romanian_guards_read_the_gloss() -> None:
    _, sem = _pair()
    assert sem.resolve("E prea frig aici, vreau lângă calorifer", MID).node_id == 9
    # The rest of "Trebuie să duc un pachet la CB202" is read in English: a delivery, no toilet.
    assert sem.resolve("Trebuie să duc un pachet la CB202", MID).node_id == 8
    # An English word with a Romanian article is that word.
    assert glossary_ro().gloss("laptopul meu", english_words())[0] == "laptop my"
