"""Every stats table, test value and check on the public logs, pinned by golden files."""

from __future__ import annotations

import pytest

from tests.conftest import DATASET, GOLDEN
from tests.golden.gen_stats import outputs

NAMES = [
    "concurrent.json",
    "discrepancies.json",
    "fastpath.json",
    "funnel.csv",
    "latency.json",
    "learning.json",
    "report.md",
    "sensitivity.json",
    "tests.json",
    "transfer.json",
]


@pytest.fixture(scope="module")
def rendered() -> dict[str, str]:
    return outputs()


def test_the_golden_set_is_complete(rendered: dict[str, str]) -> None:
    assert sorted(rendered) == NAMES
    assert sorted(p.name for p in (GOLDEN / "stats").iterdir()) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_output_matches_golden(rendered: dict[str, str], name: str) -> None:
    want = (GOLDEN / "stats" / name).read_bytes().decode()
    assert rendered[name] == want, f"regenerate with `make golden` and review the diff of {name}"


def test_golden_funnel_is_the_published_file() -> None:
    published = (DATASET.parent / "docs" / "ac_inclusion_funnel.csv").read_bytes()
    assert (GOLDEN / "stats" / "funnel.csv").read_bytes() == published
