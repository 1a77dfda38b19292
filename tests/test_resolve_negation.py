"""Negated and exclusion instructions never get a fast-path answer (issue 3, item 3)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench import baseline_resolver
from sasctl.env import Pose
from sasctl.resolve import negation
from sasctl.text import normalize
from tests.resolve_support import cases, env, promotions, resolver

NEGATED = cases("negation_cases.jsonl")
POSE = Pose(2.38, 1.66, 0.0)


def test_the_set_is_broad() -> None:
    assert len(NEGATED) >= 60
    langs = {c["lang"] for c in NEGATED}
    kinds = {c["kind"] for c in NEGATED}
    assert langs == {"en", "ro"}
    assert {"node_name", "obj_id", "class", "preference", "node_ref"} <= kinds
    ro = [c["text"] for c in NEGATED if c["lang"] == "ro"]
    assert any(not t.isascii() for t in ro) and any(t.isascii() for t in ro)
    assert sum(c["lang"] == "ro" for c in NEGATED) >= 25


@pytest.mark.parametrize("case", NEGATED, ids=lambda c: c["text"][:40])
def test_negation_escalates_and_names_the_excluded_places(case: dict[str, object]) -> None:
    r = resolver().resolve(str(case["text"]), POSE)
    assert r.method == "escalate" and r.node_id is None and r.step is None
    assert r.reason == "negation"
    assert r.negation_markers
    assert list(r.forbidden_nodes) == case["forbidden"]


def test_issue_examples_name_their_markers() -> None:
    expect = {
        "don't take me to the restroom": (("don t",), (0, 4)),
        "anywhere except cb204": (("anywhere except",), (5,)),
        "never go to a place to take a short break for personal needs": (("never",), (0,)),
        "nu mă duce la toaletă": (("nu ma duce",), (0, 4)),
    }
    for text, (markers, forbidden) in expect.items():
        r = resolver().resolve(text)
        assert (r.negation_markers, r.forbidden_nodes) == (markers, forbidden)


def test_algorithm_1_alone_sends_most_of_them_to_the_negated_place() -> None:
    # Why the guard exists: the literal cascade has no notion of negation.
    harmful = [
        c["text"]
        for c in NEGATED
        if baseline_resolver.resolve(env(), promotions(), str(c["text"]), POSE).node_id
        in c["forbidden"]
    ]
    assert "never go to a place to take a short break for personal needs" in harmful
    assert "anywhere except cb204" in harmful
    assert len(harmful) >= 50


def test_restrictive_phrasings_escalate_without_forbidding_the_target() -> None:
    for text in ["nu mă duce decât la cb204", "go nowhere but cb204", "No, take me to cb204"]:
        r = resolver().resolve(text)
        assert r.reason == "negation" and r.forbidden_nodes == ()


def test_an_infinitive_describing_the_place_stays_in_the_exclusion() -> None:
    # "a place to take ..." is the excluded place; "I want to go to cb204" is where to go instead.
    expect = {
        "stay away from a place to take a short break for personal needs": (0,),
        "hold off on going somewhere I can sit and relax": (9,),
        "instead of cb202 I want to go to cb204": (8,),
    }
    for text, forbidden in expect.items():
        assert resolver().resolve(text).forbidden_nodes == forbidden, text


@pytest.mark.parametrize(
    "text",
    [
        "go to node 7",
        "the washroom got on fire, help me find something to stop the fire",
        "take me to the notice board",
        "knot node",
        "go to the knowledge centre",
        "Mergi la nodul 5",
        "nutrition lab",
        "go to the nearest restroom",
        "stop at cb204",
        "keep going to cb204",
        "hold on, take me to cb204",
        "lasă-mă la cb204",
    ],
)
def test_words_that_only_look_negative_are_not_negation(text: str) -> None:
    assert resolver().resolve(text, POSE).negation_markers == ()


MARKER_TEXT = st.lists(
    st.sampled_from(
        "not no never except anywhere but other than nu ma duce la fara in afara de , . ! "
        "cb204 restroom go to the take me plant off limits don t".split(" ")
    ),
    max_size=10,
).map(" ".join)


@settings(max_examples=300, deadline=None)
@given(st.one_of(MARKER_TEXT, st.text(max_size=40)))
def test_whatever_the_fast_check_flags_escalates(text: str) -> None:
    flagged = negation.has_marker(tuple(normalize(text).split()))
    assert flagged == (negation.analyse(text) is not None)
    if flagged:
        assert resolver().resolve(text).reason == "negation"


# Every word of every marker (so partial and split multi-word markers occur) and common words.
MARKER_VOCABULARY = sorted(
    {w for index in (negation._PREFIX_INDEX, negation._POSTFIX_INDEX)
     for ps in index.values() for p in ps for w in p}
    | {"a", "go", "to", "the", "room", "cb204", "plant", "me", "take"}
)  # fmt: skip


@settings(max_examples=500, deadline=None)
@given(st.lists(st.sampled_from(MARKER_VOCABULARY), max_size=8))
def test_the_hashed_marker_test_is_the_full_match(words: list[str]) -> None:
    full = bool(
        negation._matches(negation._PREFIX_INDEX, words)
        or negation._matches(negation._POSTFIX_INDEX, words)
    )
    assert negation.has_marker(words) == full


@pytest.mark.parametrize(
    ("text", "flagged"),
    [("go to a room", False), ("take me in the lab", False), ("it was a miss", True),
     ("oriunde in afara de cb204", True), ("go far", False), ("go far from cb204", True)],
)  # fmt: skip
def test_first_words_of_markers_alone_are_no_marker(text: str, flagged: bool) -> None:
    assert negation.has_marker(tuple(normalize(text).split())) is flagged
