"""Bad paths and bad bytes anywhere in the CLI: one line on stderr, exit 2, nothing lost."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import DATASET, run_cli


@pytest.mark.parametrize(
    "args",
    [
        ["stats", "figures", str(DATASET), "--out", "/proc/sasctl-no"],
        ["extract", str(DATASET), "--memory", "{file}"],
        ["digest", "--memory", str(DATASET / "memory"), "--out", "/proc/sasctl-no/d.json"],
        ["refresh", str(DATASET), "--memory", "{file}"],
    ],
)
def test_unwritable_outputs_are_one_line_errors(args: list[str], tmp_path: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("keep me\n")
    res = run_cli(*[a.replace("{file}", str(blocker)) for a in args])
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert res.stderr.startswith("error: ")
    assert blocker.read_text() == "keep me\n"  # the file in the way is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # no stray staging file


@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        ("--min-l3b", "-2", "--min-l3b -2 must be at least 1"),
        ("--min-frequency", "0", "--min-frequency 0 must be at least 1"),
        ("--min-consistency", "1.5", "--min-consistency 1.5 must be in (0, 1]"),
    ],
)
def test_promotion_flags_are_range_checked(
    flag: str, value: str, message: str, tmp_path: Path
) -> None:
    res = run_cli("extract", str(DATASET), "--memory", str(tmp_path / "m"), flag, value)
    assert res.returncode == 2 and message in res.stderr
    assert not (tmp_path / "m").exists()


def test_the_one_command_app_keeps_the_root_and_group_behaviour() -> None:
    # main() builds only the command its first argument names; the rest behaves as before.
    from sasctl.cli import _only, app

    assert _only(["--help"]) is app and _only(["no-such-command"]) is app and _only([]) is app
    only = _only(["resolve", "go to cb204"])
    assert [c.callback.__name__ for c in only.registered_commands] == ["resolve"]
    assert only.registered_groups == [] and len(app.registered_commands) > 1
    assert [g.name for g in _only(["env", "check"]).registered_groups] == ["env"]
    p = run_cli("no-such-command")
    assert p.returncode == 2 and "No such command" in p.stderr
    p = run_cli("resolve", "--help")
    assert p.returncode == 0 and "Usage: sasctl resolve" in p.stdout
