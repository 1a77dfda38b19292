"""`sasctl digest --diff`: promotions added, removed and changed; entity and pattern changes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from sasctl.digest import diff_files, serialize
from sasctl.errors import DigestError
from tests.conftest import MEMORY, run_cli

OLD = MEMORY / "memory_digest_a18b610f.json"
NEW = MEMORY / "memory_digest_97241265.json"


def test_published_digests_diff() -> None:
    d = diff_files(OLD, NEW)
    assert d.old_md5 == "a18b610f06e9ded2e89f7d64bfc6357c"
    assert d.new_md5 == "97241265217eb4b08e26fb718eb21f40" and not d.identical
    added = {c.key for c in d.changes if c.section == "promotions" and c.kind == "added"}
    assert added == {
        "'go to the female ward'",
        "'go to the male ward'",
        repr("Take me somewhere I can sit and relax"),
    }
    changed = [c for c in d.changes if c.section == "promotions" and c.kind == "changed"]
    assert len(changed) == 3  # the three seed promotions gained frequency
    fire = next(c for c in changed if "washroom" in c.key)
    assert fire.before == {"node_id": 8, "frequency": 6, "examples": [fire.key[1:-1]]}
    assert fire.after is not None and fire.after["frequency"] == 16
    assert "frequency 6 -> 16" in fire.describe()
    assert d.count("promotions", "removed") == 0
    assert d.count("entities", "removed") == 4  # plant_5, window_north, lab_cb202, hydrant
    assert d.count("entities", "added") == 2 and d.count("entities", "changed") == 1
    assert d.count("patterns", "added") == 2 and d.count("global_stats", "changed") == 1


def edit(doc: dict[str, Any], tmp_path: Path, name: str) -> Path:
    path = tmp_path / name
    path.write_bytes(serialize(doc))
    return path


def test_node_change_and_removal(tmp_path: Path) -> None:
    doc = json.loads(NEW.read_bytes())
    doc["l3a_promotions_ready"][0]["node_id"] = 15
    doc["l3a_promotions_ready"][1]["instruction_examples"].append("go take a short break")
    del doc["l3a_promotions_ready"][5]
    d = diff_files(NEW, edit(doc, tmp_path, "new.json"))
    kinds = sorted((c.kind, c.key[:12]) for c in d.changes)
    assert kinds == [
        ("changed", "'It is too h"),
        ("changed", "'go to a pla"),  # paired through the shared example
        ("removed", "'Take me som"),
    ]
    hot = next(c for c in d.changes if c.key.startswith("'It is"))
    assert "node_id 14 -> 15" in hot.describe()


def test_identical_and_unloadable(tmp_path: Path) -> None:
    d = diff_files(NEW, NEW)
    assert d.identical and d.changes == ()
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(DigestError, match="cannot compare: corrupt"):
        diff_files(NEW, bad)


def test_cli_diff() -> None:
    r = run_cli("digest", "--diff", str(OLD), str(NEW))
    assert r.returncode == 0, r.stderr
    assert "a18b610f06e9ded2e89f7d64bfc6357c -> 97241265217eb4b08e26fb718eb21f40" in r.stdout
    assert "promotions added: 'go to the female ward'" in r.stdout
    j = run_cli("digest", "--diff", str(OLD), str(NEW), "--format", "json")
    assert json.loads(j.stdout)["summary"]["promotions_added"] == 3
    missing = run_cli("digest", "--diff", str(OLD), "/nonexistent/d.json")
    assert missing.returncode == 2 and "cannot compare: missing" in missing.stderr
    assert "Traceback" not in missing.stderr
