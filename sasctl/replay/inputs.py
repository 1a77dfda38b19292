"""A logged decision as the resolver's input: instruction, start pose and governing digest.

Replay and `stats sensitivity` both re-resolve logged decisions with the digest their startup
loaded (and over the live objects a v4.8 record says its filter admitted); this is the one
place that reads those inputs off a decision-frame row and finds the digest files by MD5.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sasctl.digest.load import HARD_CAP_BYTES, startup_memory_empty
from sasctl.env import Poi, Pose
from sasctl.errors import UsageError, opt
from sasctl.perception import admitted_from_record


@dataclass(frozen=True, slots=True)
class LoggedInput:
    """What the live resolver was given for one logged decision."""

    instruction: str
    pose: Pose | None  # None when the log has no start pose
    digest: str | None  # MD5 of the digest its startup loaded; None: it ran without memory
    objects: tuple[Poi, ...] = ()  # live objects the v4.8 filter admitted (perception.admitted)


def start_pose(row: dict[str, Any]) -> Pose | None:
    """The logged start pose of a decision-frame row (yaw 0 when not logged)."""
    x, y, yaw = row["start_x"], row["start_y"], row["start_yaw"]
    if x is None or y is None:
        return None
    return Pose(x, y, yaw or 0.0)


def logged_input(row: dict[str, Any]) -> LoggedInput:
    """The resolver input of a decision-frame row (with the reader's startup columns)."""
    md5, count, status = (
        row["memory_digest_hash"],
        row["m3_preferences_count"],
        row["memory_status"],
    )
    empty = startup_memory_empty(md5, count, status)
    live = admitted_from_record(row.get("perception_admitted") or ())
    return LoggedInput(row["instruction"] or "", start_pose(row), None if empty else md5, live)


def digests_by_md5(directory: Path) -> dict[str, Path]:
    """MD5 of every file under a directory (small enough to be a digest) -> that file."""
    if not directory.is_dir():
        raise UsageError(f"{directory}: {opt('digest_dir')} needs a directory of digest files")
    found: dict[str, Path] = {}
    for path in sorted(directory.rglob("*")):
        if path.is_file() and path.stat().st_size <= HARD_CAP_BYTES:
            found.setdefault(hashlib.md5(path.read_bytes()).hexdigest(), path)
    return found
