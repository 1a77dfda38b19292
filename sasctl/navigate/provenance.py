"""The 2.1 provenance fields sasctl can know about itself: version, git commit, dirty tree."""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import sasctl

GIT_TIMEOUT_S = 2.0


@dataclass(frozen=True, slots=True)
class Provenance:
    """What produced a record: sasctl's version and, for a git checkout, commit and dirtiness."""

    version: str
    git_commit: str | None
    git_dirty: bool | None


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(root), *args],
            capture_output=True,
            text=True,
            timeout=GIT_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@cache
def provenance() -> Provenance:
    """sasctl's provenance; git fields are null unless sasctl runs from its own checkout."""
    version = f"sasctl-{sasctl.__version__}"
    pkg = Path(sasctl.__file__).resolve().parent
    top = _git(pkg, "rev-parse", "--show-toplevel")
    # An installed wheel inside someone else's repository must not report that repository.
    if top is None or not (Path(top) / "sasctl" / "__init__.py").is_file():
        return Provenance(version, None, None)
    commit = _git(pkg, "rev-parse", "HEAD")
    status = _git(pkg, "status", "--porcelain", "--untracked-files=no")
    return Provenance(version, commit, None if status is None else bool(status))
