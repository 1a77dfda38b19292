"""The digest compiler: the published serialisation, the 2,000-character budget, trimming."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import polars as pl
import pytest

from sasctl.digest import compile_digest, serialize
from sasctl.errors import DigestError
from sasctl.extract.model import Memory, TaskStats
from sasctl.extract.read import read_memory
from tests.conftest import MEMORY


@pytest.mark.parametrize(
    ("name", "md5"),
    [
        ("memory_digest_97241265.json", "97241265217eb4b08e26fb718eb21f40"),
        ("memory_digest_a18b610f.json", "a18b610f06e9ded2e89f7d64bfc6357c"),
    ],
)
def test_published_digests_round_trip(name: str, md5: str) -> None:
    raw = (MEMORY / name).read_bytes()
    assert hashlib.md5(raw).hexdigest() == md5
    again = serialize(json.loads(raw))
    assert again == raw and hashlib.md5(again).hexdigest() == md5
    assert not again.endswith(b"\n")


def entity(i: int, visits: int) -> dict[str, Any]:
    return {
        "obj_id": f"object_number_{i:02d}",
        "nearest_node_id": i,
        "visit_count": visits,
        "success_rate": 0.5,
        "visual_signature_type": "landmark",
    }


def pattern(i: int, conf: float) -> dict[str, Any]:
    return {"node_id": i, "description": f"floor near plant tiled window {i}", "confidence": conf}


def promotion(i: int, freq: int, ready: bool = True) -> dict[str, Any]:
    return {
        "instruction_examples": [f"take me to the place number {i} where I can rest a while"],
        "resolved_node_id": i,
        "frequency": freq,
        "ready_for_l3a_promotion": ready,
    }


def tasks(t: TaskStats) -> pl.DataFrame:
    """An M5 frame with `t.total` tasks, `t.confirmed` of them confirmed, the last at `latest`."""
    latest = t.latest if t.latest is not None else 0.0
    return pl.DataFrame(
        {
            "timestamp": [latest - i for i in range(t.total)],
            "confirmed": [i < t.confirmed for i in range(t.total)],
        },
        schema={"timestamp": pl.Float64, "confirmed": pl.Boolean},
    )


def snapshot(n_ent: int, n_pat: int, n_pro: int, m5: TaskStats | None = None) -> Memory:
    return Memory(
        m1=[entity(i, 100 - i) for i in range(n_ent)] + [entity(99, 0)],
        m2=[pattern(i, (0.61, 0.62, 0.63, 0.64)[i]) for i in range(n_pat)],
        m3=[promotion(i, 3 + i) for i in range(n_pro)] + [promotion(50, 99, ready=False)],
        m4={
            "xplorer-c": {"platform": "xplorer-c", "navigator_version": "v4.8", "last_startup": 5.0}
        },
        m5=tasks(m5 or TaskStats(10, 3, 1776938828.9310882)),
    )


def test_sections_rank_and_never_include_unready_or_unvisited() -> None:
    d = compile_digest(snapshot(6, 4, 2))
    doc = d.doc
    assert list(doc) == [
        "generated_at",
        "platforms",
        "navigator_version",
        "global_stats",
        "top_entities",
        "top_patterns",
        "l3a_promotions_ready",
    ]
    assert [e["visits"] for e in doc["top_entities"]] == [100, 99, 98, 97, 96]
    assert [p["confidence"] for p in doc["top_patterns"]] == [0.64, 0.63, 0.62]
    assert [p["frequency"] for p in doc["l3a_promotions_ready"]] == [4, 3]  # most frequent first
    assert doc["global_stats"] == {"total_tasks": 10, "success_rate": 0.3}
    assert doc["generated_at"] == "2026-04-23T10:07:08.931088Z"  # from the data, not the clock
    assert d.chars <= 2000 and not d.warnings
    assert d.data == serialize(doc) and d.md5 == hashlib.md5(d.data).hexdigest()


def test_over_budget_trims_to_three_entities_and_two_patterns() -> None:
    full = compile_digest(snapshot(5, 3, 6), budget=100_000)
    trimmed = compile_digest(snapshot(5, 3, 6), budget=full.chars - 1)
    assert (full.entities, full.patterns) == (5, 3)
    assert (trimmed.entities, trimmed.patterns, trimmed.promotions) == (3, 2, 6)
    assert trimmed.chars <= full.chars - 1 and not trimmed.warnings


def test_further_trimming_one_of_each_then_promotions_alone() -> None:
    sizes = {}
    for ent, pat in [(3, 2), (2, 1), (1, 0), (0, 0)]:
        probe = compile_digest(snapshot(ent, pat, 6), budget=100_000)
        sizes[(ent, pat)] = probe.chars
    d = compile_digest(snapshot(5, 3, 6), budget=sizes[(2, 1)])
    assert (d.entities, d.patterns) == (2, 1)
    d = compile_digest(snapshot(5, 3, 6), budget=sizes[(0, 0)])
    assert (d.entities, d.patterns, d.promotions) == (0, 0, 6) and not d.warnings


def test_promotions_alone_over_budget_are_written_with_a_warning() -> None:
    d = compile_digest(snapshot(5, 3, 40))
    assert d.promotions == 40 and len(d.doc["l3a_promotions_ready"]) == 40
    assert (d.entities, d.patterns) == (0, 0)
    assert d.chars > 2000 and len(d.warnings) == 1 and "never trimmed" in d.warnings[0]


def test_generated_at_flag_and_empty_history() -> None:
    assert compile_digest(snapshot(1, 0, 0), "2026-01-01T00:00:00Z").doc["generated_at"] == (
        "2026-01-01T00:00:00Z"
    )
    empty = compile_digest(snapshot(0, 0, 0, TaskStats(0, 0, None)))
    assert empty.doc["generated_at"] is None
    assert empty.doc["global_stats"] == {"total_tasks": 0, "success_rate": None}


def test_compiling_twice_is_byte_identical() -> None:
    assert compile_digest(snapshot(5, 3, 6)).data == compile_digest(snapshot(5, 3, 6)).data


def test_memory_reader_names_file_line_field(tmp_path: Path) -> None:
    for name in ("M1_environment", "M2_temporal_patterns", "M4_platform_capabilities"):
        (tmp_path / f"{name}.jsonl").write_text("")
    (tmp_path / "M5_task_history.jsonl").write_text("")
    m3 = tmp_path / "M3_operator_preferences.jsonl"
    good = json.dumps(promotion(1, 5))
    m3.write_text(good + "\n" + json.dumps({**promotion(2, 5), "resolved_node_id": "9"}) + "\n")
    with pytest.raises(DigestError, match=r"M3_operator_preferences.jsonl:2: resolved_node_id"):
        read_memory(tmp_path)
    m3.write_text(good + "\n{not json\n")
    with pytest.raises(DigestError, match=r"M3_operator_preferences.jsonl:2: not valid JSON"):
        read_memory(tmp_path)
    m3.write_text(json.dumps({**promotion(2, 5), "ready_for_l3a_promotion": 1}) + "\n")
    with pytest.raises(DigestError, match=r":1: ready_for_l3a_promotion"):
        read_memory(tmp_path)
    m3.write_text(good + "\n")
    assert read_memory(tmp_path).m3[0]["frequency"] == 5


def test_memory_reader_missing_directory_or_files(tmp_path: Path) -> None:
    with pytest.raises(DigestError, match="no such memory directory"):
        read_memory(tmp_path / "nope")
    with pytest.raises(DigestError, match="run `sasctl extract"):
        read_memory(tmp_path)
    (tmp_path / "M5_task_history.jsonl").write_text("")
    with pytest.raises(DigestError, match=r"M1_environment\.jsonl: memory file missing"):
        read_memory(tmp_path)
