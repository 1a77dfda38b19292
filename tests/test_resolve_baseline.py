"""The compiled resolver answers exactly as the literal transcription of Algorithm 1 in bench/."""

from __future__ import annotations

from functools import cache

from hypothesis import given, settings
from hypothesis import strategies as st

from bench import baseline_resolver
from sasctl.audit import read_logs
from sasctl.digest.load import PromotionEntry, load_digest
from sasctl.env import Pose
from sasctl.replay.inputs import digests_by_md5
from sasctl.resolve import negation
from sasctl.resolve.resolver import Resolver
from sasctl.resolve.types import Resolution
from sasctl.text import normalize
from tests.conftest import DATASET, MEMORY
from tests.resolve_support import cases, env, pose_of, promotions, resolver


def same(r: Resolution, b: baseline_resolver.Answer) -> bool:
    return (r.node_id, r.method, r.step, r.match) == (b.node_id, b.method, b.step, b.match)


@cache
def logged() -> list[tuple[str, Pose | None, tuple[PromotionEntry, ...]]]:
    found = digests_by_md5(MEMORY)
    out = []
    for row in read_logs([DATASET / "session_a", DATASET / "session_b", DATASET / "session_c"]) \
            .decisions.iter_rows(named=True):  # fmt: skip
        promos = (
            ()
            if row["m3_preferences_count"] == 0
            else load_digest(found[row["memory_digest_hash"]]).promotions
        )
        pose = None if row["start_x"] is None else Pose(row["start_x"], row["start_y"])
        out.append((row["instruction"], pose, promos))
    return out


def test_identical_on_the_165_logged_decisions() -> None:
    rows = logged()
    assert len(rows) == 165
    compiled: dict[tuple[PromotionEntry, ...], Resolver] = {}
    for text, pose, promos in rows:
        res = compiled.setdefault(promos, Resolver(env(), promos))
        r = res.resolve(text, pose)
        assert same(r, baseline_resolver.resolve(env(), promos, text, pose)), text


def test_identical_on_the_negation_free_set() -> None:
    prepared = baseline_resolver.prepare(env(), promotions())
    for case in cases("resolve_cases.jsonl"):
        r = resolver().resolve(case["text"], pose_of(case))
        b = baseline_resolver.resolve(env(), promotions(), case["text"], pose_of(case))
        assert same(r, b), case["text"]
        # The prepared-scan baseline bench_resolve times is the same cascade.
        assert baseline_resolver.resolve_prepared(prepared, case["text"], pose_of(case)) == b


# Instructions assembled from the corridor's own vocabulary, so every step gets exercised.
VOCAB = (
    "go to the take me closest nearest cel mai apropiat plant potted radiator restroom men "
    "women toilet m f cb204 cb202 cb203 entrance exit lab window north south chair fire hydrant "
    "node nodul 5 7 14 99 hall main place short break personal needs fresh air hot somewhere sit "
    "relax female male ward washroom got help find something stop seating opens junction e1"
).split()
words = st.lists(st.sampled_from(VOCAB), min_size=0, max_size=9).map(" ".join)
poses = st.one_of(
    st.none(),
    st.builds(Pose, st.floats(-2, 10, allow_nan=False), st.floats(-2, 8, allow_nan=False)),
)


@settings(max_examples=400, deadline=None)
@given(words, poses, st.sampled_from([0.4, 0.6, 0.85]))
def test_identical_on_generated_instructions(text: str, pose: Pose | None, t: float) -> None:
    if negation.has_marker(tuple(normalize(text).split())):
        return  # the baseline has no negation guard, by design
    res = Resolver(env(), promotions(), threshold=t)
    b = baseline_resolver.resolve(env(), promotions(), text, pose, threshold=t)
    assert same(res.resolve(text, pose), b)


def test_identical_with_a_large_digest_of_overlapping_examples() -> None:
    # Enough promotions that common words' postings exceed the short-list cut-off, so the
    # instruction-side prefix filter is exercised too.
    from bench.bench_resolve import synthetic
    from sasctl.resolve import m3index

    promos = (*promotions(), *synthetic(600, seed=3))
    res = Resolver(env(), promos)
    queries = [p.examples[0] for p in promos[::7]]
    queries += [" ".join(q.split()[:-1]) for q in queries]  # one word short: partial overlap
    queries += [c["text"] for c in cases("resolve_cases.jsonl")]
    postings = res._m3._postings
    long_path = 0
    for q in queries:
        mine = frozenset(normalize(q).split())
        if sum(len(postings.get(t, ())) for t in mine) > m3index._SHORT:
            long_path += 1
        pose = Pose(2.38, 1.66)
        assert same(res.resolve(q, pose), baseline_resolver.resolve(env(), promos, q, pose)), q
    assert long_path >= 20
