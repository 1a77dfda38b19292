"""Golden outputs on session E (115 real schema-2.1 logs, August 2026): fixtures/golden/session_e.

validate (every record valid), extract with the map the robots ran with (`fixtures/env/fiir_v2`,
a verbatim copy of session E's `semantic_objects_static_v2.geojson` and route graph), the digest
of that memory, the replay against the digest directory the logs' starts loaded, and the funnel.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from sasctl.audit.validate import validate_paths
from sasctl.digest.run import digest_memory
from sasctl.env import load_env
from sasctl.extract import ExtractOptions, run_extract
from sasctl.fileio import write_atomic
from sasctl.render import json_text
from sasctl.replay.run import replay
from sasctl.stats.data import analyse
from sasctl.stats.results import compute
from sasctl.views import stats as v

ROOT = Path(__file__).resolve().parents[2]
SESSION_E = ROOT / "fixtures" / "dataset" / "data" / "session_e"
DIGESTS = SESSION_E / "day2_20260821" / "memory"
ENV_V2 = ROOT / "fixtures" / "env" / "fiir_v2"
PLATFORMS = ("xplorer-b", "xplorer-c")


def _portable(text: str) -> str:
    return text.replace(str(ROOT) + "/", "")


def outputs() -> dict[str, bytes]:
    """File name (under session_e/) -> content."""
    env = load_env(ENV_V2)
    files: dict[str, bytes] = {}
    report = validate_paths([SESSION_E])
    files["validate.json"] = _portable(json_text(report.as_dict()) + "\n").encode()
    with tempfile.TemporaryDirectory() as tmp:
        mem = Path(tmp)
        run_extract([SESSION_E], mem, env, ExtractOptions(env.policy.promotion, PLATFORMS))
        digest_memory(mem)
        for p in sorted(mem.iterdir()):
            files[f"memory/{p.name}"] = p.read_bytes()
    files["replay.json"] = (json_text(replay(SESSION_E, DIGESTS, env).as_dict()) + "\n").encode()
    funnel = v.funnel_view(compute(analyse([SESSION_E], env_dir=ENV_V2)).funnel).csv_text or ""
    files["funnel.csv"] = _portable(funnel).encode()
    return files


def generate(out_dir: Path) -> None:
    """Write fixtures/golden/session_e/*."""
    for name, data in outputs().items():
        write_atomic(out_dir / "session_e" / name, data)
