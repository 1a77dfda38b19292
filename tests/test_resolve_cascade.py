"""Each step of Algorithm 1 on the FIIR corridor: answers, reasons, match info, ambiguity."""

from __future__ import annotations

from pathlib import Path

import pytest

from sasctl.audit import read_logs
from sasctl.digest.load import PromotionEntry, load_digest
from sasctl.env import Pose
from sasctl.resolve.resolver import Resolver
from tests.conftest import DATASET
from tests.resolve_support import DIGEST_B, cases, env, pose_of, promotions, resolver

M3_KEYS = {"preference_idx", "jaccard_score", "matched_example", "frequency", "threshold"}


@pytest.mark.parametrize("case", cases("resolve_cases.jsonl"), ids=lambda c: c["text"][:40])
def test_negation_free_set(case: dict[str, object]) -> None:
    r = resolver().resolve(str(case["text"]), pose_of(case))
    assert (r.node_id, r.method, r.step) == (case["node_id"], case["method"], case["step"])
    assert r.negation_markers == () and r.forbidden_nodes == ()
    if r.node_id is not None:
        assert r.node_name == env().nodes[r.node_id].name
        assert r.reason and r.reason != "no_match"
    else:
        assert r.node_name is None and r.reason


def test_match_info_has_the_logs_shape_and_values() -> None:
    log = read_logs([DATASET / "session_b"])
    rows = [d for d in log.decisions.iter_rows(named=True) if d["m3_preference_idx"] is not None]
    assert len(rows) == 33
    res = Resolver.from_digest(env(), load_digest(DIGEST_B))
    for row in rows:
        r = res.resolve(row["instruction"])
        assert r.method == "L3a_m3_preference" and r.step == 0
        assert r.match is not None and set(r.match) == M3_KEYS
        assert r.match == {
            "preference_idx": row["m3_preference_idx"],
            "jaccard_score": row["m3_jaccard"],
            "matched_example": row["m3_matched_example"],
            "frequency": row["m3_frequency"],
            "threshold": row["m3_threshold"],
        }


def test_typo_scores_seven_of_eight() -> None:
    # The live v4.8 logged 0.857 (6/7) for this typo: its tokeniser dropped one more word than
    # the published M3 keys do. Ours gives 7/8; the node and preference are the same.
    r = resolver().resolve("the washroom got on fire, help me find something sto stop the fire")
    assert r.match is not None
    assert (r.node_id, r.match["preference_idx"], r.match["jaccard_score"]) == (8, 3, 0.875)


def test_step0_matches_must_agree_on_one_node() -> None:
    promos = [PromotionEntry(("go to the blue door",), 5, 3), PromotionEntry(("blue door",), 8, 3)]
    r = Resolver(env(), promos).resolve("go to the blue door")
    assert r.escalated and r.reason == "ambiguous_step0: nodes 5, 8"
    same = [PromotionEntry(("go to the blue door",), 5, 3), PromotionEntry(("blue door",), 5, 3)]
    r = Resolver(env(), same).resolve("go to the blue door")
    assert (r.node_id, r.step) == (5, 0)
    assert r.match is not None and r.match["preference_idx"] == 0


def test_step0_near_tie_below_threshold_does_not_resolve() -> None:
    promos = [
        PromotionEntry(("alpha beta gamma delta epsilon zeta",), 5, 3),  # 5/6 = 0.833
        PromotionEntry(("alpha beta gamma delta",), 8, 3),  # 4/5 = 0.8, under 0.82
    ]
    r = Resolver(env(), promos, threshold=0.82).resolve("alpha beta gamma delta epsilon")
    assert r.escalated
    assert r.reason == "near_tie_step0: node 5 0.833 vs node 8 0.800"
    r = Resolver(env(), promos[:1], threshold=0.82).resolve("alpha beta gamma delta epsilon")
    assert (r.node_id, r.step) == (5, 0)


def test_threshold_comes_from_policy_unless_given() -> None:
    promos = load_digest(DIGEST_B).promotions
    typo = "the washroom got on fire, help me find something sto stop the fire"
    assert Resolver(env(), promos).threshold == env().policy.m3_jaccard_threshold == 0.6
    assert Resolver(env(), promos).resolve(typo).node_id == 8
    strict = Resolver(env(), promos, threshold=0.9).resolve(typo, explain=True)
    assert strict.escalated and strict.reason == "no_match"
    assert strict.candidates["step0"][0]["jaccard"] == 0.875


def test_step1_unknown_and_ambiguous_node_ids() -> None:
    assert resolver().resolve("go to node 99").reason == "unknown_node: 99"
    assert resolver().resolve("go to node 5 or node 7").reason == "ambiguous_step1: nodes 5, 7"
    assert resolver().resolve("mergi la nodul 14").node_id == 14


def test_step2_ambiguity_in_both_directions() -> None:
    r = resolver().resolve("toilet")  # inside two names
    assert r.escalated and r.reason == "ambiguous_step2: toilet_f, toilet_m"
    r = resolver().resolve(
        "from cb202 to cb204", explain=True
    )  # two names inside it; Step 4 ties too
    assert r.reason == "ambiguous_step2: cb202, cb204"
    assert r.candidates["step4"] == {"lab_cb202": 1, "lab_cb204": 1}


def test_labels_match_on_word_boundaries() -> None:
    assert resolver().resolve("go to cb2040").reason == "no_match"
    assert resolver().resolve("go to xcb204").reason == "no_match"


def test_step4_needs_a_single_top_scorer() -> None:
    r = resolver().resolve("go to cb203")
    assert r.reason == "ambiguous_step4: lab_cb203_entrance, lab_cb203_exit (score 1)"
    r = resolver().resolve("go to the main cb203")  # main entrance outscores the exit
    assert (r.node_id, r.step) == (22, 4)


def test_step5_and_step6() -> None:
    assert resolver().resolve("go to the chair").node_id == 15
    r = resolver().resolve("go to the restroom")
    assert r.reason == "ambiguous_step5: 2 instances of 'restroom'"
    r = resolver().resolve("Take me to the closest plant")
    assert r.escalated and r.reason.startswith("step6_needs_pose")
    r = resolver().resolve("Take me to the closest plant", Pose(2.2, 4.8, 0.0), explain=True)
    assert (r.node_id, r.step) == (14, 6)
    assert [c["obj_id"] for c in r.candidates["step6"]][:2] == ["plant_5", "plant_4"]


def test_step6_near_tie_does_not_resolve() -> None:
    # Exactly between plant_2 (7.0, -0.95) and plant_1 (7.5, -0.95).
    r = resolver().resolve("Take me to the closest plant", Pose(7.25, -0.95, 0.0))
    assert r.escalated
    assert r.reason == "near_tie_step6: plant_1 0.25 m vs plant_2 0.25 m"
    r = resolver().resolve("Take me to the closest plant", Pose(7.2, -0.95, 0.0))
    assert r.node_id == 20  # 0.20 vs 0.30 m


@pytest.mark.parametrize("content", [None, b"", b"{not json", b"[1, 2]"])
def test_a_bad_digest_means_no_step0(tmp_path: Path, content: bytes | None) -> None:
    path = tmp_path / "digest.json"
    if content is not None:
        path.write_bytes(content)
    digest = load_digest(path)
    assert not digest.loaded and digest.warning
    r = Resolver.from_digest(env(), digest).resolve(
        "go to a place to take a short break for personal needs", explain=True
    )
    assert r.escalated and "step0" not in r.candidates


def test_resolution_carries_timing_and_candidates() -> None:
    r = resolver().resolve("go to cb204", explain=True)
    assert r.resolve_ms > 0
    assert r.candidates == {"step2": ["cb204"]}
    assert r.reason == "node name 'cb204'"


@pytest.mark.parametrize("bad_node", [999, -1])
def test_a_promotion_to_an_unknown_node_is_dropped_and_the_rest_keep_their_index(
    bad_node: int,
) -> None:
    promos = list(load_digest(DIGEST_B).promotions)
    fresh_air = promos[0]
    promos[0] = PromotionEntry(fresh_air.examples, bad_node, fresh_air.frequency)
    res = Resolver(env(), promos)
    assert res.dropped == ((0, promos[0]),)
    assert res.dropped_warning("d.json") == (
        f"d.json: 1 promotion(s) ignored (preference_idx 0): node(s) {bad_node} not in the"
        " route graph"
    )
    r = res.resolve(fresh_air.examples[0])
    assert r.escalated and r.reason == "no_match"
    kept = res.resolve("go to a place to take a short break for personal needs")
    assert (kept.node_id, kept.step) == (0, 0)
    assert kept.match is not None and kept.match["preference_idx"] == 1
    assert Resolver(env(), promotions()).dropped_warning() is None


def test_candidates_only_when_explaining() -> None:
    # The hot path does no diagnostic work; --explain sees every step.
    r = resolver().resolve("Take me to the closest plant", Pose(2.2, 4.8, 0.0))
    assert r.candidates == {} and r.step == 6
    e = resolver().resolve("Take me to the closest plant", Pose(2.2, 4.8, 0.0), explain=True)
    assert (e.node_id, e.step, e.reason) == (r.node_id, r.step, r.reason)
    assert set(e.candidates) == {"step5", "step6"}
