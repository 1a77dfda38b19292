"""load_digest (§5.4): a defective digest is a warning and no memory, never a crash."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import orjson
import pytest

from sasctl.digest import load_digest
from sasctl.digest.load import KEPT, MAX_DIGEST_BYTES
from tests.conftest import MEMORY, run_cli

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


def fleet_digest(n: int) -> dict[str, Any]:
    """The published digest with n synthetic promotions after its own, less frequent than
    those (8 down to 3, falling with i)."""
    doc = json.loads(PUBLISHED.read_bytes())
    doc["l3a_promotions_ready"] += [
        {
            "instruction_examples": [f"fleet parcel p{i} for dock d{i}", f"deliver p{i} to d{i}"],
            "node_id": i % 24,
            "frequency": 3 + 5 * (n - i) // n,
        }
        for i in range(n)
    ]
    return doc


def test_an_oversized_digest_keeps_its_most_frequent_promotions(tmp_path: Path) -> None:
    path = tmp_path / "fleet.json"
    doc = fleet_digest(10_000)
    path.write_text(json.dumps(doc, indent=2))
    size = path.stat().st_size
    assert size > MAX_DIGEST_BYTES
    d = load_digest(path)
    assert d.loaded and d.size_bytes == size
    kept = {(p.examples[0], p.frequency) for p in d.promotions}
    total = len(doc["l3a_promotions_ready"])
    assert 0 < len(kept) < total
    # The budget's best: every kept promotion is at least as frequent as every trimmed one.
    freqs = sorted((p["frequency"] for p in doc["l3a_promotions_ready"]), reverse=True)
    assert min(f for _, f in kept) >= freqs[len(kept) - 1]
    # File order is kept (the six published ones, most frequent of all, first).
    assert [p.frequency for p in d.promotions[:6]] == [19, 17, 17, 16, 9, 8]
    trimmed = total - len(kept)
    assert d.warning == (
        f"{path}: digest is {size} bytes, over the {MAX_DIGEST_BYTES}-byte budget: kept the "
        f"{len(kept)} most frequent of {total} promotions ({trimmed} trimmed), "
        "0 top entities and 0 top patterns"
    )
    kept_doc = {k: v for k, v in doc.items() if k in KEPT}
    kept_doc.update(top_entities=[], top_patterns=[])
    kept_doc["l3a_promotions_ready"] = [
        p
        for p in doc["l3a_promotions_ready"]
        if (p["instruction_examples"][0], p["frequency"]) in kept
    ]
    assert len(orjson.dumps(kept_doc, option=orjson.OPT_INDENT_2)) <= MAX_DIGEST_BYTES


def test_an_oversized_digest_without_promotions_to_spare_loads_whole(tmp_path: Path) -> None:
    # What the navigator does not keep (here a padding key) is not what the budget measures.
    path = tmp_path / "big.json"
    doc = json.loads(PUBLISHED.read_bytes())
    doc["padding"] = "x" * MAX_DIGEST_BYTES
    path.write_text(json.dumps(doc))
    d = load_digest(path)
    assert d.loaded and len(d.promotions) == 6 and len(d.top_entities) == 3
    assert (
        d.warning is not None
        and "kept the 6 most frequent of 6 promotions (0 trimmed)" in d.warning
    )


def test_over_the_hard_cap_is_not_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sasctl.digest.load.HARD_CAP_BYTES", 2 * MAX_DIGEST_BYTES)
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(fleet_digest(25_000)))
    d = load_digest(path)
    assert path.stat().st_size > 2 * MAX_DIGEST_BYTES
    assert d.status == "too_large" and not d.loaded and d.size_bytes == path.stat().st_size
    assert d.promotions == () and "continuing without memory" in (d.warning or "")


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


def test_a_kept_promotion_of_an_oversized_digest_answers_at_step_0(tmp_path: Path) -> None:
    path = tmp_path / "fleet.json"
    path.write_text(json.dumps(fleet_digest(10_000), indent=2))
    d = load_digest(path)
    kept = d.promotions[-1]  # the least frequent one kept
    assert kept.examples[0].startswith("fleet parcel")
    p = run_cli("resolve", kept.examples[0], "--digest", str(path), "--format", "json")
    assert p.returncode == 0, p.stderr
    rec = json.loads(p.stdout)
    assert (rec["method"], rec["step"], rec["node_id"]) == ("L3a_m3_preference", 0, kept.node_id)
    (line,) = p.stderr.splitlines()  # one warning line: how many were trimmed
    assert line.startswith(f"warning: {path}: digest is ") and " trimmed)" in line
    trimmed = next(e for e in fleet_digest(10_000)["l3a_promotions_ready"][::-1])
    p = run_cli("resolve", trimmed["instruction_examples"][0], "--digest", str(path), "-f", "json")
    assert json.loads(p.stdout)["method"] != "L3a_m3_preference"
