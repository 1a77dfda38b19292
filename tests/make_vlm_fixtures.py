"""Write fixtures/vlm/: replay scripts made of the authors' real Qwen 3.5 4B replies.

Run `python -m tests.make_vlm_fixtures` when the dataset changes; the files are committed and
`tests/test_vlm_backends.py` checks they are up to date.

`sit_and_relax.jsonl` is Table 10: the S3new instruction answered with node 9 six times and
node 15 once (decision 5), each a real reply, plus real confirmation replies per node.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "fixtures" / "dataset" / "data"
OUT = ROOT / "fixtures" / "vlm"
SIT = "Take me somewhere I can sit and relax"
MISSIONS = DATA / "session_a" / "mission_folders"
# Table 10, decisions 1..7: six real node-9 replies with the one node-15 reply fifth.
TABLE_10 = [
    "20260423_111403/mission_1_radiator",
    "20260423_111403/mission_3_radiator",
    "20260423_111403/mission_4_radiator",
    "20260423_112335/mission_2_radiator",
    "20260423_111403/mission_6_junction_e1",
    "20260423_112335/mission_4_radiator",
    "20260423_112335/mission_6_radiator",
]
NODE_IDS = {
    "toilet_m": 0, "cb204": 5, "cb202": 8, "radiator": 9, "plant_5": 14, "junction_e1": 15,
    "plant_3": 19, "plant_2": 20, "plant_1": 21, "cb203_entrance": 22,
}  # fmt: skip


def _reply(folder: str, name: str) -> str:
    return (MISSIONS / folder / name).read_text(encoding="utf-8")


def _confirmations() -> list[dict[str, Any]]:
    """One real confirmation reply per node that has one: the first positive, else the first."""
    chosen: dict[int, tuple[bool, str]] = {}
    for path in sorted(DATA.glob("session_*/mission_folders/*/*/vlm_confirmation_response.txt")):
        node = NODE_IDS.get(path.parent.name.split("_", 2)[2])
        text = path.read_text(encoding="utf-8")
        positive = json.loads(text).get("at_target") is True
        if node is not None and (node not in chosen or (positive and not chosen[node][0])):
            chosen[node] = (positive, text)
    return [{"confirm_node": n, "reply": chosen[n][1]} for n in sorted(chosen)]


def sit_and_relax() -> list[dict[str, Any]]:
    """The Table 10 script."""
    rows: list[dict[str, Any]] = [
        {"instruction": SIT, "reply": _reply(f, "vlm_decision_response.txt")} for f in TABLE_10
    ]
    return rows + _confirmations()


def render(rows: list[dict[str, Any]]) -> str:
    """JSONL text, one entry per line, stable."""
    return "".join(json.dumps(r, ensure_ascii=False, sort_keys=True) + "\n" for r in rows)


FILES = {"sit_and_relax.jsonl": sit_and_relax}


def main() -> None:
    """Write every fixture."""
    OUT.mkdir(parents=True, exist_ok=True)
    for name, build in FILES.items():
        (OUT / name).write_text(render(build()), encoding="utf-8")
        print(f"wrote {OUT / name}")


if __name__ == "__main__":
    main()
