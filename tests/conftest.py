"""Shared test fixtures: repository paths and a CLI runner."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"
DATASET = FIXTURES / "dataset" / "data"
GOLDEN = FIXTURES / "golden"
MEMORY = DATASET / "memory"
# Sessions A-C, the logs the paper's numbers and the published memory files come from; data/
# also holds session E (schema 2.1, August 2026), which those tests must not silently absorb.
AC_LOGS = str(DATASET / "session_[abc]")
SESSION_E = DATASET / "session_e"


@pytest.fixture
def dataset() -> Path:
    """The public dataset's data/ directory (sessions A-C, memory, digests)."""
    return DATASET


def run_cli(
    *args: str, stdin: str | None = None, cwd: Path | None = None, timeout: float = 120
) -> subprocess.CompletedProcess[str]:
    """Run `python -m sasctl ARGS` in a subprocess, as a user would."""
    return subprocess.run(
        [sys.executable, "-m", "sasctl", *args],
        input=stdin,
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        timeout=timeout,
    )
