"""Corroborating evidence from the VLM prompts saved beside the audit logs.

The audit log does not carry the YOLO detections a pre-v4.8 resolver saw, but the prompts of
the session's L3b missions list the semantic objects (static and YOLO) the navigator held at
the time. Replay quotes them for a record it cannot reproduce; it never uses them to resolve.
Layout (public dataset): `<session>/audits/<log>.jsonl` and
`<session>/mission_folders/<session_id>/<mission>/vlm_decision_prompt.txt`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

_POSE = re.compile(r"Robot pose: x=(-?[\d.]+), y=(-?[\d.]+)")
_OBJECT = re.compile(
    r'^\s*-\s+(?P<cls>.+?) "(?P<obj>[^"]+)" \((?P<src>yolo|static)[^)]*\)'
    r" -> node (?P<node>\d+) \((?P<dist>[\d.]+)m from robot\)"
)


def session_prompts(audit_file: Path, session_id: str) -> list[Path]:
    """The saved L3b decision prompts of one audit session, sorted."""
    root = audit_file.parent.parent / "mission_folders" / session_id
    if not root.is_dir():
        return []
    return sorted(root.glob("*/vlm_decision_prompt.txt"))


def nearest_detections(audit_file: Path, session_id: str, class_name: str) -> list[dict[str, Any]]:
    """Per saved prompt of the session: robot pose and the nearest YOLO object of the class."""
    out: list[dict[str, Any]] = []
    for prompt in session_prompts(audit_file, session_id):
        try:
            text = prompt.read_text(encoding="utf-8", errors="replace")
        except OSError:
            continue
        pose = _POSE.search(text)
        found = []
        for line in text.splitlines():
            m = _OBJECT.match(line)
            if m and m["src"] == "yolo" and m["cls"] == class_name:
                found.append((float(m["dist"]), m["obj"], int(m["node"])))
        if not found:
            continue
        dist, obj, node = min(found)
        out.append(
            {
                "prompt": prompt.relative_to(audit_file.parent.parent).as_posix(),
                "robot_pose_xy": [float(pose[1]), float(pose[2])] if pose else None,
                "yolo_instances": len(found),
                "nearest_yolo": {"obj_id": obj, "node_id": node, "distance_m": dist},
            }
        )
    return out
