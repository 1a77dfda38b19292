"""`sasctl vlm prompt` output is byte-identical to the reviewed golden prompts."""

from __future__ import annotations

import pytest

from tests.conftest import GOLDEN, run_cli
from tests.golden import gen_vlm


@pytest.fixture(scope="module")
def fresh() -> dict[str, str]:
    return gen_vlm.outputs()


@pytest.mark.parametrize("name", sorted(gen_vlm.CASES))
def test_prompt_matches_golden(fresh: dict[str, str], name: str) -> None:
    assert fresh[name] == (GOLDEN / "vlm" / name).read_text(encoding="utf-8")


def test_cli_output_is_the_golden_prompt() -> None:
    instr, digest, pose, _ = gen_vlm.CASES["decision_sit_relax_digest_97241265.txt"]
    assert instr is not None and digest is not None
    r = run_cli("vlm", "prompt", instr, "--digest", str(digest), "--pose", pose)
    assert r.returncode == 0, r.stderr
    assert r.stdout == (GOLDEN / "vlm" / "decision_sit_relax_digest_97241265.txt").read_text()
    c = run_cli("vlm", "prompt", "--confirm", "20")
    assert c.stdout == (GOLDEN / "vlm" / "confirm_node_20_contextual.txt").read_text()


def test_confirm_prompt_for_a_pose_based_node_is_refused() -> None:
    r = run_cli("vlm", "prompt", "--confirm", "0")
    assert r.returncode == 2 and "confirmed by pose" in r.stderr
