"""The README's tour runs as shown from a fresh clone (after `make setup`): see readme_tour."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import FIXTURES, ROOT
from tests.readme_tour import Command, commands, mask, run_tour


def test_the_tour_is_found() -> None:
    cmds = commands(ROOT / "README.md")
    assert len(cmds) > 25
    assert any(c.background for c in cmds) and any(c.fails for c in cmds)
    starts = ("sasctl", "printf", "cat", "SASCTL_")  # what a user types, nothing hidden
    assert all(c.text.startswith(starts) for c in cmds), [
        c.text for c in cmds if not c.text.startswith(starts)
    ]


def test_numbers_are_masked_and_failures_read_from_the_shown_output() -> None:
    assert mask("go to x -> node 5  19.2 µs") == mask("go to x -> node 5  7.0 µs")
    assert mask("resolved in 8.16 ms") == mask("resolved in 34.0 µs")
    assert mask("node 5") != mask("node x")
    assert Command(1, "sasctl x", ["error: no"]).fails
    assert not Command(1, "sasctl x", ["warning: no"]).fails


def test_every_readme_command_runs_as_shown(tmp_path: Path) -> None:
    problems = run_tour(ROOT / "README.md", FIXTURES, tmp_path)
    assert not problems, "\n\n".join(problems)
