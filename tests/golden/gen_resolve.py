"""Golden replay report: `sasctl resolve --replay` on the fixture dataset, as JSON."""

from __future__ import annotations

from pathlib import Path

from sasctl.env import default_env
from sasctl.fileio import write_atomic
from sasctl.render import json_text
from sasctl.replay.run import replay

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "fixtures" / "dataset" / "data"


def replay_json() -> str:
    """The replay report of sessions A-C (and anything else under data/) against data/memory."""
    return json_text(replay(DATA, DATA / "memory", default_env()).as_dict()) + "\n"


def generate(out_dir: Path) -> None:
    """Write fixtures/golden/resolve/replay.json."""
    write_atomic(out_dir / "resolve" / "replay.json", replay_json().encode())
