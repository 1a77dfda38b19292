"""Golden memory: M1..M5 and the digest extracted from the dataset logs (fixtures/golden/memory)."""

from __future__ import annotations

import shutil
from pathlib import Path

from sasctl.digest.run import digest_memory
from sasctl.env import default_env
from sasctl.extract import ExtractOptions, run_extract
from tests.conftest import AC_LOGS

PLATFORMS = ("xplorer-b", "xplorer-c")


def build(out: Path) -> None:
    """`sasctl extract DATASET --platforms xplorer-b,xplorer-c --out OUT` + `sasctl digest OUT`."""
    env = default_env()
    run_extract([AC_LOGS], out, env, ExtractOptions(env.policy.promotion, PLATFORMS))
    digest_memory(out)


def generate(out_dir: Path) -> None:
    """Regenerate fixtures/golden/memory/ from scratch."""
    target = out_dir / "memory"
    shutil.rmtree(target, ignore_errors=True)
    build(target)
