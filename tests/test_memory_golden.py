"""Golden tests on the dataset logs (issue 4, item 5) and the extract/digest commands."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import pytest

from sasctl.audit import read_logs
from sasctl.digest import load_digest
from sasctl.digest.run import digest_memory
from sasctl.env import default_env
from sasctl.extract import ExtractOptions, MemoryFormat, extract_memory, run_extract
from tests.conftest import AC_LOGS, GOLDEN, MEMORY, run_cli
from tests.golden.gen_memory import build
from tests.memory_logs import decision, startup, write_log

SIT = "Take me somewhere I can sit and relax"
SEED_PROMOTED = (
    "go to a place to take a short break for personal needs",
    "the washroom got on fire, help me find something to stop the fire",
    "It is too hot in here, take me somewhere I can get some fresh air",
)
PUBLISHED_DIGEST = MEMORY / "memory_digest_97241265.json"


def ready(m3: list[dict[str, Any]]) -> dict[str, int]:
    """Promoted instruction example -> node."""
    return {
        ex: r["resolved_node_id"]
        for r in m3
        if r["ready_for_l3a_promotion"]
        for ex in r["instruction_examples"]
    }


@pytest.fixture(scope="module")
def public_m3() -> list[dict[str, Any]]:
    env = default_env()
    return extract_memory(read_logs([AC_LOGS]), env, ExtractOptions(env.policy.promotion)).m3


def test_public_logs_promote_only_sit_and_relax(public_m3: list[dict[str, Any]]) -> None:
    assert ready(public_m3) == {SIT: 9}
    sit = next(r for r in public_m3 if SIT in r["instruction_examples"])
    assert sit["method_distribution"] == {"L3b_vlm": 7, "L3a_m3_preference": 3}
    assert sit["frequency"] == 10 and sit["consistency"] == 0.9


def test_seed_promoted_instructions_are_not_promoted_from_public_logs(
    public_m3: list[dict[str, Any]],
) -> None:
    by_example = {ex: r for r in public_m3 for ex in r["instruction_examples"]}
    for text in SEED_PROMOTED:
        r = by_example[text]
        assert r["ready_for_l3a_promotion"] is False, text
        assert r["frequency"] >= 3 and r["consistency"] >= 0.8  # the other two criteria hold
    # "too hot" has one public L3b resolution, but to node 15, not to its node 14
    hot = by_example[SEED_PROMOTED[2]]
    assert hot["resolved_node_id"] == 14 and hot["method_distribution"]["L3b_vlm"] == 1


def seed_log(path: Path) -> Path:
    """A synthetic seed session: three L3b resolutions of each promotion of the 97241265
    digest, to that promotion's node, before session A (as the authors' seed sessions were)."""
    doc = json.loads(PUBLISHED_DIGEST.read_bytes())
    records: list[dict[str, Any]] = [startup(1_776_000_000.0, "xplorer-c")]
    seq = 0
    for p in doc["l3a_promotions_ready"]:
        for _ in range(3):
            seq += 1
            records.append(
                decision(
                    1_776_000_000.0 + 60 * seq,
                    seq,
                    p["instruction_examples"][0],
                    "L3b_vlm",
                    p["node_id"],
                    "xplorer-c",
                    confirmed=True,
                    confidence="HIGH",
                )
            )
    return write_log(path, records)


def test_public_logs_plus_seed_promote_the_digests_six(tmp_path: Path) -> None:
    env = default_env()
    logs = [AC_LOGS, seed_log(tmp_path / "seed" / "audit_seed.jsonl")]
    m3 = extract_memory(read_logs(logs), env, ExtractOptions(env.policy.promotion)).m3
    published = load_digest(PUBLISHED_DIGEST)
    expected = {p.examples[0]: p.node_id for p in published.promotions}
    assert len(expected) == 6
    assert ready(m3) == expected


def test_seed_digest_carries_the_same_promotions(tmp_path: Path) -> None:
    env = default_env()
    logs = [AC_LOGS, seed_log(tmp_path / "seed" / "audit_seed.jsonl")]
    run_extract(logs, tmp_path / "mem", env, ExtractOptions(platforms=("xplorer-b", "xplorer-c")))
    _, d = digest_memory(tmp_path / "mem")
    ours = {(tuple(p["instruction_examples"]), p["node_id"]) for p in d.doc["l3a_promotions_ready"]}
    theirs = load_digest(PUBLISHED_DIGEST).promotions
    assert ours == {(p.examples, p.node_id) for p in theirs}


def test_golden_memory_files(tmp_path: Path) -> None:
    build(tmp_path)
    golden = GOLDEN / "memory"
    names = sorted(p.name for p in golden.iterdir())
    assert names == sorted(p.name for p in tmp_path.iterdir())
    assert "memory_digest.json" in names and "M4_xplorer-b.jsonl" in names
    for name in names:
        assert (tmp_path / name).read_bytes() == (golden / name).read_bytes(), name


@pytest.mark.parametrize("fmt", [MemoryFormat.jsonl, MemoryFormat.parquet])
def test_rerun_is_byte_identical(tmp_path: Path, fmt: MemoryFormat) -> None:
    env = default_env()
    opts = ExtractOptions(env.policy.promotion, ("xplorer-b", "xplorer-c"))
    digests = []
    for run in ("one", "two"):
        r = run_extract([AC_LOGS], tmp_path / run, env, opts, fmt)
        assert all(p.suffix == f".{fmt.value}" for p in r.files)
        digests.append(digest_memory(tmp_path / run)[1].data)
    one = {p.name: p.read_bytes() for p in (tmp_path / "one").iterdir()}
    two = {p.name: p.read_bytes() for p in (tmp_path / "two").iterdir()}
    assert one == two and digests[0] == digests[1]
    # the digest does not depend on the storage format
    assert digests[0] == (GOLDEN / "memory" / "memory_digest.json").read_bytes()


def test_jsonl_is_canonical(tmp_path: Path) -> None:
    """Every line is what fileio.dumps_canonical makes of it (M5 is written by polars)."""
    from sasctl.fileio import dumps_canonical

    for path in (GOLDEN / "memory").glob("*.jsonl"):
        for line in path.read_bytes().splitlines():
            assert dumps_canonical(json.loads(line)) == line, path.name


def test_snapshot_rebuild_removes_the_other_format(tmp_path: Path) -> None:
    env = default_env()
    run_extract([AC_LOGS], tmp_path, env, ExtractOptions(), MemoryFormat.parquet)
    (tmp_path / "notes.txt").write_text("mine")
    r = run_extract([AC_LOGS], tmp_path, env, ExtractOptions(), MemoryFormat.jsonl)
    assert sorted(p.suffix for p in r.removed) == [".parquet"] * 7
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".parquet") == []
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_cli_extract_and_digest(tmp_path: Path) -> None:
    out = tmp_path / "memory"
    r = run_cli("extract", AC_LOGS, "--platforms", "xplorer-b,xplorer-c", "--memory", str(out))
    assert r.returncode == 0, r.stderr
    assert "17 logs, 165 decisions" in r.stdout and "1 ready for promotion" in r.stdout
    d = run_cli("digest", "--memory", str(out), "--out", str(out / "memory_digest.json"))
    assert d.returncode == 0, d.stderr
    data = (out / "memory_digest.json").read_bytes()
    md5 = hashlib.md5(data).hexdigest()
    assert f"md5 {md5}, {len(data)} bytes" in d.stdout
    assert data == (GOLDEN / "memory" / "memory_digest.json").read_bytes()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["extract", "nope/", "--memory", "x"], "nope/: no such file or directory"),
        (
            ["extract", AC_LOGS, "--memory", "x", "--memory-format", "xml"],
            "choose jsonl or parquet",
        ),
        (["extract", AC_LOGS, "--memory", "x", "--platforms", ","], "--platforms"),
        (["extract", AC_LOGS, "--memory", "x", "--min-consistency", "2"], "must be in (0, 1]"),
        (["digest"], "give a memory directory"),
        (["digest", "--memory", "nope/"], "no such memory directory"),
    ],
)
def test_cli_usage_errors(tmp_path: Path, args: list[str], message: str) -> None:
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
