"""The digest we compile is the one `sasctl resolve` loads; a defective one leaves it working."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sasctl.digest.load import MAX_DIGEST_BYTES
from tests.conftest import GOLDEN, run_cli

PUBLIC_DIGEST = GOLDEN / "memory" / "memory_digest.json"  # compiled from the public logs
SIT = "Take me somewhere I can sit and relax"


def resolve(*args: str) -> tuple[dict[str, object], str]:
    r = run_cli("resolve", *args, "--format", "json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), r.stderr


@pytest.mark.parametrize(
    ("content", "why"),
    [
        (None, "not found"),
        (b"", "empty"),
        (b'{"l3a_promotions_ready": [{"instruction_examples": ["Take me', "not valid JSON"),
        (b"[1, 2]", "not a JSON object"),
        (b'{"l3a_promotions_ready": 5}', "not a list"),
        (b"{" + b" " * (2 * MAX_DIGEST_BYTES + 1) + b"}", "byte limit"),
    ],
    ids=["missing", "empty", "corrupt", "array", "wrong-shape", "over-hard-cap"],
)
def test_resolve_survives_a_defective_digest(
    tmp_path: Path, content: bytes | None, why: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # (The hard cap is 64 MiB; a smaller one keeps the over-the-cap file small.)
    monkeypatch.setattr("sasctl.digest.load.HARD_CAP_BYTES", 2 * MAX_DIGEST_BYTES)
    path = tmp_path / "memory_digest.json"
    if content is not None:
        path.write_bytes(content)
    out, err = resolve("go to lab_cb204", "--digest", str(path))
    assert out["node_id"] == 5 and out["method"] == "L3a_deterministic"
    assert why in err and "continuing without memory" in err
    # without memory, a learned instruction is not answered from Step 0
    out, _ = resolve(SIT, "--digest", str(path))
    assert out["method"] != "L3a_m3_preference"


def test_our_digest_drives_step_0() -> None:
    out, err = resolve(SIT, "--digest", str(PUBLIC_DIGEST))
    assert out["method"] == "L3a_m3_preference" and out["node_id"] == 9 and out["step"] == 0
    assert "warning" not in err
    # not promoted from the public logs alone, so not answered from memory
    hot, _ = resolve(
        "It is too hot in here, take me somewhere I can get some fresh air",
        "--digest",
        str(PUBLIC_DIGEST),
    )
    assert hot["method"] != "L3a_m3_preference"


def test_seed_digest_transfers_the_six(tmp_path: Path) -> None:
    """Public logs + the seed session -> extract -> digest -> every promoted instruction is
    answered at Step 0 by the node the published 97241265 digest names."""
    from tests.test_memory_golden import PUBLISHED_DIGEST, seed_log

    seed = seed_log(tmp_path / "seed" / "audit_seed.jsonl")
    mem = tmp_path / "memory"
    assert run_cli("extract", str(GOLDEN.parent / "dataset" / "data"), str(seed),
                   "--memory", str(mem)).returncode == 0  # fmt: skip
    assert run_cli("digest", "--memory", str(mem)).returncode == 0
    published = json.loads(PUBLISHED_DIGEST.read_bytes())["l3a_promotions_ready"]
    instructions = tmp_path / "six.txt"
    instructions.write_text("".join(p["instruction_examples"][0] + "\n" for p in published))
    r = run_cli(
        "resolve", "--file", str(instructions), "--digest", str(mem / "memory_digest.json"),
        "--format", "json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    got = [json.loads(line) for line in r.stdout.splitlines()]
    assert [(g["method"], g["node_id"]) for g in got] == [
        ("L3a_m3_preference", p["node_id"]) for p in published
    ]
