"""Property tests for the resolver (issue 3, item 8)."""

from __future__ import annotations

import dataclasses

from hypothesis import given, settings
from hypothesis import strategies as st

from sasctl.digest.load import PromotionEntry
from sasctl.env import Pose, euclidean
from sasctl.resolve.resolver import PROXIMITY_NEAR_TIE_M, Resolver
from sasctl.resolve.types import Resolution
from sasctl.text import normalize, tokenize
from tests.resolve_support import env, promotions, resolver
from tests.test_resolve_baseline import poses, words

texts = st.one_of(words, st.text(max_size=80))


def timeless(r: Resolution) -> Resolution:
    return dataclasses.replace(r, resolve_ms=0.0)


@settings(max_examples=300, deadline=None)
@given(texts, poses)
def test_deterministic(text: str, pose: Pose | None) -> None:
    a = resolver().resolve(text, pose)
    b = Resolver(env(), promotions()).resolve(text, pose)
    assert timeless(a) == timeless(b)


# Promotions as a hand-edited or stale digest may hold them: some name nodes the map lacks.
node_ids = st.one_of(st.sampled_from(sorted(env().nodes)), st.integers(-3, 1000))
promotion_lists = st.lists(
    st.builds(
        PromotionEntry,
        st.lists(words.filter(str.strip), min_size=1, max_size=3).map(tuple),
        node_ids,
        st.integers(1, 20),
    ),
    max_size=6,
)


@st.composite
def digests_and_instructions(
    draw: st.DrawFn,
) -> tuple[tuple[PromotionEntry, ...], str]:
    """Promotions and an instruction that is often one of their examples, so Step 0 answers."""
    promos = tuple(draw(promotion_lists))
    examples = [e for p in promos for e in p.examples]
    text = draw(st.sampled_from(examples) if examples and draw(st.booleans()) else texts)
    return promos, text


@settings(max_examples=300, deadline=None)
@given(texts, poses)
def test_a_resolved_node_exists_and_an_escalation_names_no_node(
    text: str, pose: Pose | None
) -> None:
    check_resolution(resolver().resolve(text, pose))


@settings(max_examples=300, deadline=None)
@given(digests_and_instructions(), poses)
def test_a_resolved_node_exists_whatever_nodes_the_promotions_name(
    case: tuple[tuple[PromotionEntry, ...], str], pose: Pose | None
) -> None:
    promos, text = case
    res = Resolver(env(), promos)
    assert [i for i, _ in res.dropped] == [
        i for i, p in enumerate(promos) if p.node_id not in env().nodes
    ]
    r = res.resolve(text, pose)
    check_resolution(r)
    if r.match is not None:  # preference_idx is the position in the digest's own list
        assert promos[r.match["preference_idx"]].node_id == r.node_id


def check_resolution(r: Resolution) -> None:
    """A resolution names an existing node with its step, or escalates naming none."""
    if r.escalated:
        assert (r.node_id, r.node_name, r.step, r.match) == (None, None, None, None)
        assert r.reason
        assert set(r.forbidden_nodes) <= set(env().nodes)
    else:
        assert r.node_id in env().nodes
        assert r.node_name == env().nodes[r.node_id].name
        assert r.step in range(7)
        assert (r.method == "L3a_m3_preference") == (r.step == 0) == (r.match is not None)
        assert not r.negation_markers


@settings(max_examples=300, deadline=None)
@given(texts, poses, st.lists(st.integers(0, 10_000), min_size=1, max_size=6), st.integers(0, 23))
def test_an_unrelated_promotion_changes_nothing(
    text: str, pose: Pose | None, ids: list[int], node: int
) -> None:
    before = resolver().resolve(text, pose)
    mine = tokenize(normalize(text))
    example = " ".join(f"zq{i}" for i in ids if f"zq{i}" not in mine)
    extra = PromotionEntry((example or "zqzq",), node, 5)
    after = Resolver(env(), (*promotions(), extra)).resolve(text, pose)
    assert timeless(after) == timeless(before)


@settings(max_examples=300, deadline=None)
@given(st.floats(-2, 10, allow_nan=False), st.floats(-2, 8, allow_nan=False))
def test_step6_never_resolves_a_near_tie(x: float, y: float) -> None:
    r = resolver().resolve("take me to the closest plant", Pose(x, y))
    plants = sorted(euclidean(x, y, p.x, p.y) for p in env().pois if p.class_name == "potted plant")
    if r.escalated:
        assert r.reason.startswith("near_tie_step6")
        assert plants[1] - plants[0] < PROXIMITY_NEAR_TIE_M
    else:
        assert r.step == 6
        assert plants[1] - plants[0] >= PROXIMITY_NEAR_TIE_M
