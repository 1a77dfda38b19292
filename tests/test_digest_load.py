"""load_digest (§5.4): a defective digest is a warning and no memory, never a crash."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sasctl.digest import load_digest
from sasctl.digest.load import MAX_DIGEST_BYTES
from tests.conftest import MEMORY

PUBLISHED = MEMORY / "memory_digest_97241265.json"


def test_published_digest_loads() -> None:
    d = load_digest(PUBLISHED)
    assert d.loaded and d.md5 == "97241265217eb4b08e26fb718eb21f40" and d.size_bytes == 1844
    assert [(p.examples[0][:20], p.node_id, p.frequency) for p in d.promotions] == [
        ("It is too hot in her", 14, 19),
        ("go to a place to tak", 0, 17),
        ("go to the female war", 4, 17),
        ("the washroom got on ", 8, 16),
        ("go to the male ward", 0, 9),
        ("Take me somewhere I ", 9, 8),
    ]
    assert len(d.top_entities) == 3 and len(d.top_patterns) == 2
    assert d.global_stats == {"total_tasks": 373, "success_rate": 0.29} and d.warning is None


def test_no_digest_given() -> None:
    d = load_digest(None)
    assert d.status == "none" and not d.loaded and d.promotions == ()


@pytest.mark.parametrize(
    ("content", "status", "why"),
    [
        (None, "missing", "not found"),
        (b"", "empty", "empty"),
        (b"  \n\t", "empty", "empty"),
        (b'{"l3a_promotions_ready": [', "corrupt", "not valid JSON"),
        (b"\xff\xfe{}", "corrupt", "not valid JSON"),
        (b"[1, 2, 3]", "invalid", "not a JSON object"),
        (b'"digest"', "invalid", "not a JSON object"),
        (b'{"l3a_promotions_ready": {"a": 1}}', "invalid", "not a list"),
    ],
)
def test_defective_digest_means_no_memory(
    tmp_path: Path, content: bytes | None, status: str, why: str
) -> None:
    path = tmp_path / "memory_digest.json"
    if content is not None:
        path.write_bytes(content)
    d = load_digest(path)
    assert d.status == status and not d.loaded and d.promotions == ()
    assert d.warning is not None and why in d.warning and "continuing without memory" in d.warning


def test_over_one_megabyte_is_not_read(tmp_path: Path) -> None:
    path = tmp_path / "big.json"
    doc = json.loads(PUBLISHED.read_bytes())
    doc["padding"] = "x" * MAX_DIGEST_BYTES
    path.write_text(json.dumps(doc))
    d = load_digest(path)
    assert d.status == "too_large" and not d.loaded and d.size_bytes == path.stat().st_size


def test_malformed_promotions_are_dropped_with_a_warning(tmp_path: Path) -> None:
    doc = json.loads(PUBLISHED.read_bytes())
    doc["l3a_promotions_ready"] += [
        {"instruction_examples": "not a list", "node_id": 1},
        {"instruction_examples": ["ok"], "node_id": "7"},
        {"instruction_examples": ["ok"], "node_id": True},
        {"instruction_examples": [], "node_id": 2},
        "a string",
    ]
    doc["top_entities"] = "wrong"
    path = tmp_path / "d.json"
    path.write_text(json.dumps(doc, indent=2))
    d = load_digest(path)
    assert d.loaded and len(d.promotions) == 6 and d.top_entities == ()
    assert d.warning is not None and "5 malformed promotion(s) ignored" in d.warning


def test_wrongly_shaped_sections_are_ignored(tmp_path: Path) -> None:
    path = tmp_path / "d.json"
    path.write_text(json.dumps({"top_patterns": [1, {"node_id": 2}], "global_stats": [1]}))
    d = load_digest(path)
    assert d.loaded and d.promotions == () and d.top_patterns == ({"node_id": 2},)
    assert d.global_stats == {}
