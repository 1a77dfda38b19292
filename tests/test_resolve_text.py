"""§4.2 normalisation and the M3 token keys."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sasctl.resolve.refs import node_refs, node_refs_of
from sasctl.text import (
    fold,
    instruction_key,
    normalize,
    normalize_nocache,
    tokenize,
    tokenize_nocache,
)
from tests.conftest import MEMORY


def m3_records() -> list[dict[str, object]]:
    lines = (MEMORY / "M3_operator_preferences.jsonl").read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines if line.strip()]


def test_every_published_m3_key_is_reproduced() -> None:
    records = m3_records()
    assert len(records) == 45
    checked = 0
    for rec in records:
        for example in rec["instruction_examples"]:
            assert instruction_key(example) == rec["instruction_key"], example
            checked += 1
    assert checked == 48


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (
            "go to a place to take a short break for personal needs",
            ["break", "needs", "personal", "place", "short", "take"],
        ),
        (
            "It is too hot in here, take me somewhere I can get some fresh air",
            ["air", "fresh", "get", "here", "hot", "some", "somewhere", "take", "too"],
        ),
        ("go to node 7", ["7", "node"]),
        ("du-te la cb202", ["cb202", "te"]),
        ("go to cb203_exit", ["cb203_exit"]),
    ],
)
def test_issue_examples(text: str, key: list[str]) -> None:
    assert instruction_key(text) == key


def test_romanian_diacritics_are_stripped() -> None:
    # Both the comma-below (ș ț) and the cedilla (ş ţ) forms occur in real Romanian text.
    assert normalize("ĂăÂâÎîȘșŞşȚțŢţ") == "aaaaiisssstttt"
    assert normalize("Nu mă duce la toaletă") == "nu ma duce la toaleta"
    assert normalize("  go_to\tLAB_CB204!! ") == "go to lab cb204"
    assert fold("ÎNCĂPERE") == "incapere"


def test_cached_and_uncached_agree() -> None:
    for text in ["Ţară", "go to lab_cb204", "İstanbul", "x\u0301y"]:
        assert normalize(text) == normalize_nocache(text)
        assert tokenize(text) == tokenize_nocache(text)


@given(st.text(max_size=60))
def test_normalisation_is_idempotent(text: str) -> None:
    once = normalize(text)
    assert normalize(once) == once
    assert once == once.strip()
    assert "  " not in once
    assert "_" not in once
    assert once == once.lower() or not once.isascii()


@given(st.text(max_size=60))
def test_tokens_are_stable_under_normalisation_except_underscores(text: str) -> None:
    # normalize turns "_" into a space, the only way it can split a token.
    assert tokenize(normalize(text)) == tokenize(fold(text).replace("_", " "))


@given(st.text(max_size=60))
def test_resolver_step0_tokens_equal_example_tokens(text: str) -> None:
    from sasctl.resolve.m3index import example_tokens
    from sasctl.resolve.resolver import _prepare

    assert _prepare(text)[2] == example_tokens(text)


@given(st.text(max_size=80) | st.text(st.characters(max_codepoint=127), max_size=80))
def test_fast_normalisation_equals_the_regex_reference(text: str) -> None:
    from sasctl.text import normalize_regex

    assert normalize_nocache(text) == normalize_regex(text)


REF_TEXT = st.lists(
    st.sampled_from(["node", "nodul", "anode", "nodes", "7", "12", "007", "7b", "1" * 20, " ",
                     "  ", "_", "-", ",", ".", "\t", "go", "to", "Node", "NODUL", "é", "٧", "5"]),
    max_size=8,
).map("".join)  # fmt: skip


@settings(max_examples=400, deadline=None)
@given(REF_TEXT)
def test_node_refs_from_words_equal_the_pattern(text: str) -> None:
    norm = normalize_nocache(text)
    assert node_refs_of(text, norm, tuple(norm.split())) == tuple(node_refs(text))
