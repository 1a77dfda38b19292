"""Small, schema-valid audit logs written by hand for the memory tests (M1-M5, digest, refresh)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import orjson


def startup(ts: float, platform: str, version: str = "v4.8", **extra: Any) -> dict[str, Any]:
    """A navigator_startup record (schema 2.0)."""
    rec: dict[str, Any] = {
        "_type": "navigator_startup",
        "timestamp": ts,
        "_seq": 0,
        "platform_id": platform,
        "version": version,
        "audit_schema_version": "2.0",
        "context_server": f"http://{platform}:8080",
        "vlm_model": "qwen3.5:4b",
        "policy_path": "/VLM/policy.yaml",
        "pose_based_radius_m": 1.5,
        "memory_status": "loaded",
        "memory_loaded": True,
        "m3_preferences_count": 6,
    }
    rec.update(extra)
    return rec


def decision(
    ts: float,
    seq: int,
    instruction: str,
    method: str,
    node: int | None,
    platform: str,
    *,
    confirmed: bool | None = None,
    confidence: str | None = None,
    scene: str | None = None,
    objects: list[tuple[str, str]] | None = None,
    conf_method: str = "vlm_landmark",
    conf_parse: str = "ok",
    nav_s: float | None = 30.0,
    reroutes: int = 0,
    allowed: bool = True,
    vlm_parse: str | None = None,
) -> dict[str, Any]:
    """A decision record; a confirmation is attached when `confirmed` or `scene` is given."""
    rec: dict[str, Any] = {
        "_type": "decision",
        "timestamp": ts,
        "_seq": seq,
        "platform_id": platform,
        "instruction": instruction,
        "resolution_method": method,
        "node_id": node,
        "node_name": None if node is None else f"node_{node}",
        "validation": {"allowed": allowed, "reason": "ALLOW" if allowed else "BLOCK"},
        "nav_outcome": "not_dispatched"
        if method == "escalated"
        else ("mission_complete" if allowed else "blocked"),
        "timing": {"resolve_ms": 0.1, "vlm_ms": 5000.0 if method == "L3b_vlm" else 0.0},
        "reroute_count": reroutes,
        "confirmation": None,
        "vlm_response": None,
    }
    if nav_s is not None:
        rec["timing"]["nav_total_s"] = nav_s
    if confirmed is not None or scene is not None:
        rec["confirmation"] = {
            "confirmation_method": conf_method,
            "signature_type": "none" if conf_method == "pose_based" else "landmark",
            "confirmed": confirmed,
            "confidence": confidence,
            "scene_context": scene,
            "parse_status": conf_parse,
            "payload": {
                "identified_objects": [
                    {"label": label, "position": pos, "salience": "high"}
                    for label, pos in objects or []
                ]
            },
        }
    if vlm_parse is not None:
        rec["vlm_response"] = {"node_id": node, "parse_status": vlm_parse, "raw_reason": ""}
    return rec


def write_log(path: Path, records: list[dict[str, Any]]) -> Path:
    """Write records as one JSONL audit log, a session_start first."""
    first = records[0]
    start = {
        "_type": "session_start",
        "timestamp": first["timestamp"] - 1.0,
        "session_id": path.stem,
        "platform_id": first["platform_id"],
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"".join(orjson.dumps(r) + b"\n" for r in [start, *records]))
    return path


RELAX = "Take me somewhere I can sit and relax"
MALE = "go to the male ward"


def hand_logs(directory: Path) -> list[Path]:
    """The hand-computed log set of tests/test_extract_hand.py: two robots, twelve decisions."""
    b = [
        startup(1000.0, "xplorer-b"),
        decision(
            1010.0,
            1,
            "go to the radiator",
            "L3a_deterministic",
            9,
            "xplorer-b",
            confirmed=True,
            confidence="HIGH",
            nav_s=20.0,
            scene="radiator mounted on wall above tiled floor",
            objects=[("radiator", "center"), ("floor", "bottom")],
        ),
        decision(
            1020.0,
            2,
            RELAX,
            "L3b_vlm",
            9,
            "xplorer-b",
            confirmed=True,
            confidence="HIGH",
            nav_s=30.0,
            conf_parse="partial",
            scene="radiator mounted near wall above tiled floor",
            objects=[("radiator", "left")],
        ),
        decision(
            1030.0,
            3,
            RELAX,
            "L3b_vlm",
            9,
            "xplorer-b",
            confirmed=False,
            confidence="MEDIUM",
            nav_s=0.0,
            scene="radiator mounted on wall above floor",
            objects=[("radiator", "center"), ("radiator_main", "center")],
        ),
        decision(1040.0, 4, RELAX, "L3a_m3_preference", 9, "xplorer-b", nav_s=40.0),
    ]
    c = [
        startup(2000.0, "xplorer-c"),
        decision(
            2010.0,
            1,
            "sit and relax, take me somewhere I can",
            "L3b_vlm",
            15,
            "xplorer-c",
            confirmed=False,
            confidence="LOW",
            nav_s=50.0,
            scene="plant on right, chair leg on left",
            objects=[("chair", "left")],
        ),
        startup(3000.0, "xplorer-c", version="v4.9"),
        decision(
            3010.0,
            1,
            "go to cb204",
            "L3a_deterministic",
            5,
            "xplorer-c",
            confirmed=True,
            confidence="HIGH",
            nav_s=25.0,
            reroutes=1,
            scene="doors centered, floor extends forward",
        ),
        decision(
            3020.0,
            2,
            "It is too hot in here",
            "escalated",
            None,
            "xplorer-c",
            nav_s=None,
            vlm_parse="no_json",
        ),
        decision(
            3030.0, 3, "go to cb204", "L3a_deterministic", 5, "xplorer-c", nav_s=None, allowed=False
        ),
        decision(
            3040.0,
            4,
            MALE,
            "L3b_vlm",
            0,
            "xplorer-c",
            confirmed=True,
            confidence="HIGH",
            conf_method="pose_based",
            scene="pose-based confirmation at (0.50, 0.19)",
        ),
        decision(
            3050.0,
            5,
            MALE,
            "L3b_vlm",
            0,
            "xplorer-c",
            confirmed=True,
            confidence="HIGH",
            conf_method="pose_based",
            scene="pose-based confirmation at (0.52, 0.19)",
        ),
        decision(
            3060.0,
            6,
            "Go to the MALE ward!",
            "L3a_m3_preference",
            0,
            "xplorer-c",
            confirmed=True,
            confidence="HIGH",
            conf_method="pose_based",
            scene="pose-based confirmation at (0.48, 0.16)",
        ),
        decision(
            3070.0,
            7,
            "go to cb204",
            "L3a_deterministic",
            5,
            "xplorer-c",
            confirmed=False,
            confidence="MEDIUM",
            nav_s=35.0,
            scene="doors are centered, floor extends forward",
        ),
    ]
    return [
        write_log(directory / "b" / "audit_b.jsonl", b),
        write_log(directory / "c" / "audit_c.jsonl", c),
    ]
