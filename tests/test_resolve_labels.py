"""Label indexes built where a step first needs them (issue 16) answer as the whole index does."""

from __future__ import annotations

import dataclasses
import pickle
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.synth_map import write_map
from sasctl import cache
from sasctl.env import Pose, load_env
from sasctl.env.model import Poi, PoiRows, poi_rows
from sasctl.resolve.labels import NameSpans, PhraseIndex, _name_spans
from sasctl.resolve.resolver import Resolver
from sasctl.text import normalize_lines, normalize_many, normalize_nocache

# Label-like texts: few letters so that labels share words, and the separators normalisation
# folds (underscores, punctuation, runs of spaces, tabs, other whitespace, non-ASCII).
label_text = st.text(alphabet="ab_ -\t\x1f.Ăé1", max_size=12)
word = st.sampled_from(["a", "b", "ab", "ba", "1", "a1", "b1"])
word_lists = st.lists(word, max_size=6)


@settings(max_examples=300, deadline=None)
@given(st.lists(label_text, max_size=8))
def test_normalised_lines_are_each_texts_normal_form(texts: list[str]) -> None:
    lines = normalize_lines(texts)
    assert lines == [normalize_nocache(t) for t in texts]
    assert normalize_many(texts) == [tuple(line.split()) for line in lines]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.lists(word, max_size=4), max_size=10), word_lists)
def test_a_lazy_index_finds_what_the_whole_index_finds(
    labels: list[list[str]], words: list[str]
) -> None:
    lines = [" ".join(ws) for ws in labels]
    payloads = list(range(len(lines)))
    whole = PhraseIndex((tuple(ws), p) for ws, p in zip(labels, payloads, strict=True))
    lazy = PhraseIndex.lazy(lines, payloads)
    repeating = PhraseIndex.lazy(lines, lambda: payloads, repeating=True)
    assert lazy.find(words) == whole.find(words) == repeating.find(words)
    assert lazy.payloads(words) == whole.payloads(words)


def test_a_lazy_index_is_built_only_for_words_that_start_a_label() -> None:
    index = PhraseIndex.lazy(["plant 1", "plant 2", "room 3"], [1, 2, 3])
    assert index.find(["take", "me", "to", "the", "closest", "window"]) == []
    assert index._pending is not None  # no word starts a label: nothing built
    assert index.find(["go", "to", "plant", "2"]) == [(2, 4, (2,))]
    assert index._pending is None


@settings(max_examples=300, deadline=None)
@given(st.lists(st.lists(word, max_size=4), max_size=10), word_lists)
def test_name_spans_answer_as_the_whole_span_index(
    names: list[list[str]], words: list[str]
) -> None:
    ids = list(range(len(names)))
    whole = _name_spans(ids, [tuple(ws) for ws in names])
    spans = NameSpans(ids, [" ".join(ws) for ws in names])
    norm = " ".join(words)
    assert spans.get(norm) == whole.get(norm, ())
    assert spans.build() == whole


def test_poi_rows_are_the_dataclasss_own() -> None:
    rows = [
        ("plant_1", "potted plant", 3, "none", "decor", 1.5, -2.0, {"size": "small"}, "static"),
        ("", "", 0, "", "", 0.0, 0.0, {}, "manual"),
    ]
    built = poi_rows(list(zip(*rows, strict=True)))
    want = [Poi(*row) for row in rows]
    assert built == want
    for a, b in zip(built, want, strict=True):
        assert type(a) is Poi and dataclasses.astuple(a) == dataclasses.astuple(b)
    with pytest.raises(dataclasses.FrozenInstanceError):
        built[0].x = 0.0  # type: ignore[misc]


INSTRUCTIONS = (
    "take me to the closest plant", "go to room_13", "junction", "room", "13",
    "go to plant_21", "the small plant by the window", "the large one near the door",
    "go to lab_23", "r23", "laboratory", "go to node 17", "go to the kitchen sink", "",
)  # fmt: skip


def test_labels_built_on_first_use_answer_as_labels_built_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(cache.OFF_VAR, "0")
    env = load_env(write_map(tmp_path, 2_500))
    whole = Resolver(env)
    whole.labels.complete()
    for text in INSTRUCTIONS:
        lazy = Resolver(env)  # a fresh one per instruction: each builds what its first needs
        for pose in (Pose(7.0, 9.0), Pose(40.0, 3.0)):
            for explain in (False, True):
                a = lazy.resolve(text, pose, explain=explain)
                b = whole.resolve(text, pose, explain=explain)
                assert dataclasses.replace(a, resolve_ms=0.0) == dataclasses.replace(
                    b, resolve_ms=0.0
                ), text
    first = Resolver(env)
    first.resolve("take me to the closest plant", Pose(7.0, 9.0))
    assert first.labels.names._pending is not None  # no word of it starts a node name


def test_name_spans_pickle_as_the_built_index() -> None:
    spans = NameSpans([1, 2], ["room 5", "lab b 2"])
    again = pickle.loads(pickle.dumps(spans))
    assert again.build() == spans.build() == _name_spans([1, 2], [("room", "5"), ("lab", "b", "2")])
    assert again.get("b") == (2,) and again.get("room 5") == ()


def test_poi_rows_build_each_poi_once_and_stand_for_the_tuple() -> None:
    rows = [
        (f"plant_{i}", "potted plant", i, "none", "decor", float(i), -1.0, {"n": str(i)}, "s")
        for i in range(5)
    ]
    want = tuple(Poi(*row) for row in rows)
    lazy = PoiRows(list(zip(*rows, strict=True)))
    assert len(lazy) == 5 and lazy.column("x") == (0.0, 1.0, 2.0, 3.0, 4.0)
    one = lazy[3]
    assert one == want[3] and one.attributes == {"n": "3"} and lazy[-2] is one
    assert lazy._all is None  # reading one POI built only that one
    assert lazy == want and want == lazy and list(lazy) == list(want)
    assert list(lazy)[3] is one and lazy[1:3] == want[1:3]
    assert pickle.loads(pickle.dumps(lazy)) == want
    with pytest.raises(IndexError):
        lazy[5]
    with pytest.raises(ValueError):
        PoiRows([("a",), ("b", "c")])


def test_a_live_object_set_builds_its_indexes_before_the_next_resolve(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # A derived world has no cache key; its lazy indexes would otherwise be built inside the
    # first resolve() after each change and counted in the logged resolve_ms.
    from sasctl.env import default_env
    from sasctl.resolve.labels import Labels
    from sasctl.resolve.resolver import Resolver

    built: list[int] = []
    real = Labels.complete
    monkeypatch.setattr(Labels, "complete", lambda self: (built.append(1), real(self))[1])
    r = Resolver(default_env())
    live = r.with_objects((r.env.pois[0],))
    assert built == [1] and live is r.with_objects((r.env.pois[0],))  # the set kept: no rebuild
    assert built == [1]
