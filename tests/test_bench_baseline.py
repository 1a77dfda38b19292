"""The benchmark's pure-Python baseline computes what the polars extractor computes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from bench.baseline_extract import extract_baseline
from bench.synth import write_synthetic_logs
from sasctl.audit import read_logs
from sasctl.env import default_env
from sasctl.extract import ExtractOptions, extract_memory
from tests.conftest import DATASET
from tests.memory_logs import hand_logs


def both(paths: list[Any]) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    env = default_env()
    ours = extract_memory(
        read_logs(paths), env, ExtractOptions(env.policy.promotion, ("xplorer-b", "xplorer-c"))
    )
    theirs = extract_baseline(paths, env)
    return (
        {
            "M1_environment": ours.m1,
            "M2_temporal_patterns": ours.m2,
            "M3_operator_preferences": ours.m3,
            "M4_platform_capabilities": list(ours.m4.values()),
            "M5_task_history": ours.published_m5().to_dicts(),
        },
        theirs,
    )


def test_baseline_agrees_on_the_dataset() -> None:
    ours, base = both([DATASET])
    assert base["M3_operator_preferences"] == ours["M3_operator_preferences"]
    assert base["M1_environment"] == ours["M1_environment"]
    assert base == ours  # and on M2, M4, M5 too


@pytest.mark.parametrize("source", ["hand", "synthetic"])
def test_baseline_agrees_on_synthetic_logs(tmp_path: Path, source: str) -> None:
    if source == "hand":
        paths: list[Any] = hand_logs(tmp_path)
    else:
        paths = write_synthetic_logs(tmp_path, 3000, seed=7, files=6)
    ours, base = both(paths)
    assert ours["M2_temporal_patterns"] or source == "synthetic"
    assert base == ours
