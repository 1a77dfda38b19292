"""A realistic, seeded synthetic audit-log generator for benchmarks (and the lead's validate bench).

Records are shaped like the public session A-C logs (schema 2.0, plus some 2.1 files with the
provenance fields and failed-escalation records): FIIR corridor nodes and POIs, the instructions
the authors used, vision confirmations with scene texts, poses, YOLO and battery telemetry, about
1.5 KB per decision. Every record validates against `schemas/audit_v2.json`. The same
(n_decisions, seed, files) always gives byte-identical files.
"""

from __future__ import annotations

import argparse
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import orjson

from sasctl.env import Environment, default_env

T0 = 1_776_851_530.0  # 2026-04-22, the first public session-A start
PLATFORMS = {
    "xplorer-b": ("single-rpi5", "Xplorer-B: single RPi5 (Nav2 + YOLO on same processor)"),
    "xplorer-c": ("dual-rpi5", "Xplorer-C: dual RPi5 (saim=Nav2, nav=YOLO dedicated)"),
}
SERVER = {"xplorer-b": "http://192.168.xxx.xxx:8080", "xplorer-c": "http://192.168.xxx.xxy:8080"}


@dataclass(frozen=True, slots=True)
class Task:
    """An instruction the operator gives, how it usually resolves, and how often it is given."""

    instruction: str
    node_id: int
    weight: float
    learned: bool = False  # resolved by the VLM first, then by the M3 preference (Step 0)


# The public logs' instruction mix (repositioning commands dominate), plus VLM-only requests.
TASKS: tuple[Task, ...] = (
    Task("go to cb204", 5, 20),
    Task("go to node 7", 7, 12),
    Task("go to toilet m", 0, 4),
    Task("go to lab_cb204", 5, 4),
    Task("go to cb202", 8, 3),
    Task("go to the radiator", 9, 3),
    Task("go to plant 2", 20, 2),
    Task("go to plant 5", 14, 2),
    Task("go to cb203 entrance", 22, 1),
    Task("go to cb203 exit", 23, 1),
    Task("go to toilet f", 4, 1),
    Task("Take me to the closest plant", 19, 4),
    Task("go to a place to take a short break for personal needs", 0, 6, learned=True),
    Task("the washroom got on fire, help me find something to stop the fire", 8, 5, learned=True),
    Task("It is too hot in here, take me somewhere I can get some fresh air", 14, 5, learned=True),
    Task("Take me somewhere I can sit and relax", 9, 4, learned=True),
    Task("go to the female ward", 4, 2, learned=True),
    Task("go to the male ward", 0, 2, learned=True),
    Task("Take me to the farthest plant", 21, 1),
    Task("go to the closest place i can pee", 0, 0.5),
    Task("there is an earthquake, help me get out of the building", 2, 0.3),
    Task("go to the middle of the map", 13, 0.3),
)
VLM_ONLY = frozenset({18, 19, 20, 21})  # indexes of TASKS that only the VLM resolves

SCENES: dict[str, tuple[str, ...]] = {
    "potted plant": (
        "plant sits on tiled floor beside window",
        "plant on floor near window wall",
        "plant sits beside white wall and black baseboard",
        "plant sits left of white wall with black baseboard",
        "next to another plant, near window",
        "centered in frame, near window with other plants nearby",
    ),
    "window": ("plant on floor near window wall", "window sill above tiled floor near plant"),
    "radiator": (
        "radiator mounted on wall above tiled floor",
        "radiator mounted near wall, above tiled floor",
        "radiator sits on floor with small support block",
    ),
    "laboratory": (
        "doors centered, floor extends forward",
        "doors are centered, floor extends forward",
        "corridor leading to rooms, no lab visible",
        "doorway opens to lab area with cabinets and windows",
        "corridor view into room with glass partitions and furniture",
    ),
    "fire hydrant": (
        "fire extinguisher is right of center, no lab visible",
        "fire extinguisher on right, door in background",
    ),
    "emergency_exit": ("indoor hallway with white walls and baseboards",),
    "chair": ("plant on right, chair leg on left, wall behind",),
}
DESCRIPTIONS = (
    "tiled floor with dark strip leading to doorway",
    "white radiator fins and support leg",
    "potted plant on window sill",
    "tiled floor with plant and chair leg",
)


class _Writer:
    """Builds the records of one synthetic deployment; all randomness comes from `rng`."""

    def __init__(self, env: Environment, rng: random.Random) -> None:
        self.env = env
        self.rng = rng
        self.weights = [t.weight for t in TASKS]
        self.poi_at: dict[int, list[Any]] = {}
        for p in env.pois:
            self.poi_at.setdefault(p.nearest_node_id, []).append(p)

    def startup(self, ts: float, platform: str, schema: str, session_id: str) -> list[bytes]:
        arch, desc = PLATFORMS[platform]
        start: dict[str, Any] = {
            "_type": "session_start",
            "timestamp": ts,
            "session_id": session_id,
            "log_path": f"/home/fiir-eq2/Documents/VLM/logs/audit_{session_id}.jsonl",
            "session_dir": f"/VLM/logs/{session_id}",
            "platform_id": platform,
        }
        boot: dict[str, Any] = {
            "_type": "navigator_startup",
            "timestamp": ts + 0.0005,
            "_seq": 0,
            "platform_id": platform,
            "version": "v4.8" if schema == "2.0" else "v4.8-review",
            "audit_schema_version": schema,
            "context_server": SERVER[platform],
            "vlm_model": "qwen3.5:4b",
            "policy_path": "/VLM/policy.yaml",
            "poi_signatures_loaded": len(self.env.pois) - 3,
            "pose_based_radius_m": 1.5,
            "memory_digest_path": "/home/fiir-eq2/Documents/VLM/memory/memory_digest.json",
            "memory_status": "loaded",
            "memory_loaded": True,
            "m3_preferences_count": 6,
            "m3_jaccard_threshold": 0.6,
            "memory_digest_hash": "97241265217eb4b08e26fb718eb21f40",
            "memory_digest_size_bytes": 1844,
            "context_server_url": SERVER[platform],
            "odom_topic": "/platform/odom/filtered",
            "yolo_dedup_radius_m": 1.5,
            "yolo_min_observations": 3,
            "platform_profile": {
                "architecture": arch,
                "description": desc,
                "yolo_diag_topic": "/yolo26/diagnostics",
                "battery_topics": {"front": "/front_battery_state", "rear": "/rear_battery_state"},
            },
        }
        if schema != "2.0":
            boot.update(
                git_commit=f"{self.rng.getrandbits(160):040x}",
                git_dirty=False,
                geojson_md5=f"{self.rng.getrandbits(128):032x}",
                route_graph_md5=f"{self.rng.getrandbits(128):032x}",
                vlm_quantization="Q4_K_M",
                sas_text_version="1.2",
                m3_abstention_margin=0.05,
                experiment_id="synthetic",
                protocol_version="E-1.0",
            )
        return [orjson.dumps(start), orjson.dumps(boot)]

    def decision(
        self, ts: float, seq: int, platform: str, session_id: str, schema: str
    ) -> dict[str, Any]:
        rng = self.rng
        idx = rng.choices(range(len(TASKS)), self.weights)[0]
        task = TASKS[idx]
        node = task.node_id
        if idx in VLM_ONLY or (task.learned and rng.random() < 0.3):
            method = "L3b_vlm"
            if rng.random() < 0.08:  # the VLM sometimes picks a neighbouring node
                node = rng.choice(sorted(self.env.nodes))
        elif task.learned:
            method = "L3a_m3_preference"
        else:
            method = "L3a_deterministic"
        if method == "L3b_vlm" and schema != "2.0" and rng.random() < 0.1:
            return self._escalated(ts, seq, platform, task.instruction)
        target = self.env.nodes[node]
        sx, sy = rng.choice(((2.27, 4.71), (0.5, 0.19), (2.15, 4.49), (6.5, 4.67)))
        dist = self.env.distance(sx, sy, node)
        nav_s = round(rng.uniform(12.0, 80.0), 2)
        outcome = rng.choices(("mission_complete", "missed", "fallback_missed"), (86, 5, 9))[0]
        vlm_ms = rng.uniform(4000.0, 11000.0) if method == "L3b_vlm" else 0.0
        ex, ey = target.x + rng.gauss(0, 0.2), target.y + rng.gauss(0, 0.2)
        rec: dict[str, Any] = {
            "timestamp": ts,
            "instruction": task.instruction,
            "resolution_method": method,
            "node_id": node,
            "node_name": target.name,
            "validation": {
                "allowed": True,
                "reason": "ALLOW: all checks passed",
                "checks_passed": [
                    "action_in_allowlist: ComputeRoute",
                    f"node_exists: {node}",
                    f"goal_distance_ok: {dist:.2f}m <= 50.0m",
                ],
                "checks_failed": [],
            },
            "nav_outcome": outcome,
            "cycle_number": 1,
            "timing": {
                "resolve_ms": rng.uniform(0.05, 0.7),
                "vlm_ms": vlm_ms,
                "nav_total_s": nav_s,
            },
            "reroute_count": 1 if rng.random() < 0.03 else 0,
            "blocked_attempts": [],
            "confirmation": self._confirmation(ts, node, target.name, ex, ey),
            "vlm_response": None,
            "images": {
                "start": f"{session_id}/mission_{seq}_{target.name}/start.jpg",
                "finish": f"{session_id}/mission_{seq}_{target.name}/finish.jpg",
            },
            "extra": {
                "start_pose": [sx, sy, round(rng.uniform(-3.14, 3.14), 4)],
                "end_pose": [round(ex, 4), round(ey, 4), round(rng.uniform(-3.14, 3.14), 4)],
                "xy_error_m": round(abs(rng.gauss(0, 0.25)), 3),
                "distance_traveled_m": round(dist * rng.uniform(1.0, 1.5), 3),
                "m3_promotion_triggered": method == "L3a_m3_preference",
                "m3_match_info": None,
                "yolo": {
                    "fps": round(rng.uniform(4.8, 5.6), 2),
                    "inference_ms": round(rng.uniform(150, 180), 2),
                    "detections": rng.randint(0, 3),
                },
                "battery": {
                    side: {
                        "voltage": round(rng.uniform(11.5, 12.2), 1),
                        "current": round(rng.uniform(0.7, 1.9), 2),
                        "percentage": round(rng.uniform(7000, 8100), 1),
                        "present": True,
                    }
                    for side in ("front", "rear")
                },
            },
            "_type": "decision",
            "_seq": seq,
            "platform_id": platform,
        }
        if method == "L3a_m3_preference":
            rec["extra"]["m3_match_info"] = {
                "preference_idx": idx % 6,
                "jaccard_score": 1.0,
                "matched_example": task.instruction,
                "frequency": rng.randint(5, 20),
                "threshold": 0.6,
            }
        elif method == "L3b_vlm":
            rec["vlm_response"] = {
                "raw_reason": f"The instruction matches the static object at node {node} "
                f"({target.name}), the best fit among the objects in the prompt.",
                "node_id": node,
                "prompt_chars": rng.randint(6000, 24000),
                "image_chars": rng.randint(100_000, 120_000),
                "vlm_ms": round(vlm_ms, 2),
                "eval_count": rng.randint(50, 70),
                "tokens_per_sec": round(rng.uniform(55, 62), 1),
            }
        return rec

    def _confirmation(
        self, ts: float, node: int, name: str, ex: float, ey: float
    ) -> dict[str, Any] | None:
        rng = self.rng
        pois = self.poi_at.get(node)
        if not pois:
            return None
        poi = pois[0]
        if poi.visual_signature_type == "none":
            d = round(abs(rng.gauss(0.2, 0.05)), 2)
            return {
                "audit_schema_version": "2.0",
                "confirmation_method": "pose_based",
                "signature_type": "none",
                "node_id": node,
                "node_name": name,
                "confirmed": True,
                "confidence": "HIGH",
                "distance_m": d,
                "radius_m": 1.5,
                "objects_expected": [],
                "scene_context": f"pose-based confirmation at ({ex:.2f}, {ey:.2f})",
                "timestamp": ts - 0.0004,
            }
        confirmed = rng.random() < 0.45
        scene = rng.choice(SCENES.get(poi.class_name, SCENES["laboratory"]))
        label = scene.split()[0]
        return {
            "audit_schema_version": "2.0",
            "confirmation_method": "vlm_landmark",
            "signature_type": poi.visual_signature_type,
            "node_id": node,
            "node_name": name,
            "confirmed": confirmed,
            "confidence": "HIGH" if confirmed else rng.choice(("MEDIUM", "LOW")),
            "objects_expected": [p.obj_id for p in pois],
            "scene_description": rng.choice(DESCRIPTIONS),
            "scene_context": scene,
            "reasoning": f"{poi.obj_id} {'is clearly visible' if confirmed else 'not visible'}",
            "payload": {
                "identified_objects": [
                    {"label": label, "position": "center", "salience": "high"},
                    {"label": "floor", "position": "bottom", "salience": "low"},
                ]
            },
            "parse_status": "ok",
            "timestamp": ts - 0.0004,
        }

    def _escalated(self, ts: float, seq: int, platform: str, instruction: str) -> dict[str, Any]:
        # Schema 2.1: an L3b attempt that returned no parseable JSON; never dispatched.
        return {
            "timestamp": ts,
            "instruction": instruction,
            "resolution_method": "escalated",
            "node_id": None,
            "node_name": None,
            "validation": None,
            "nav_outcome": "not_dispatched",
            "cycle_number": 1,
            "timing": {"resolve_ms": self.rng.uniform(0.3, 0.7), "vlm_ms": 30000.0},
            "reroute_count": 0,
            "blocked_attempts": [],
            "confirmation": None,
            "vlm_response": {
                "raw_reason": "",
                "node_id": None,
                "parse_status": "no_json",
                "prompt_chars": self.rng.randint(6000, 24000),
                "eval_count": 0,
            },
            "images": {"start": None, "finish": None},
            "extra": {
                "m3_promotion_triggered": False,
                "m3_match_info": None,
                "resolution_step": None,
                "escalation_reason": "vlm_timeout",
            },
            "_type": "decision",
            "_seq": seq,
            "platform_id": platform,
        }


MAX_UNEVEN = 46  # decisions in the largest uneven file: 48 lines with the two startup records


def file_sizes(n_decisions: int, files: int, seed: int, uneven: bool) -> list[int]:
    """Decisions per file: an even split, or (uneven) sizes from 1 to MAX_UNEVEN as in the real
    logs (3-48 lines a file), most files small, summing to n_decisions."""
    base, extra = divmod(n_decisions, files)
    sizes = [base + (1 if i < extra else 0) for i in range(files)]
    if not uneven or not 1 <= base < MAX_UNEVEN:
        return sizes
    rng = random.Random(seed + 1_000_003)  # its own stream: the records stay those of `seed`
    mean = n_decisions / files
    sizes = [min(MAX_UNEVEN, 1 + int(rng.expovariate(1 / max(mean - 1, 0.5)))) for _ in sizes]
    while (diff := n_decisions - sum(sizes)) != 0:
        i = rng.randrange(files)
        step = 1 if diff > 0 else -1
        if 1 <= sizes[i] + step <= MAX_UNEVEN:
            sizes[i] += step
    return sizes


def write_synthetic_logs(
    out_dir: Path, n_decisions: int, seed: int = 0, files: int = 100, uneven: bool = False
) -> list[Path]:
    """Write `n_decisions` decision records spread over `files` audit logs; returns the paths.

    `uneven` gives the files the real logs' spread of sizes (see `file_sizes`)."""
    env = default_env()
    rng = random.Random(seed)
    w = _Writer(env, rng)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = max(1, min(files, max(n_decisions, 1)))
    sizes = file_sizes(n_decisions, files, seed, uneven)
    paths: list[Path] = []
    ts = T0
    for i in range(files):
        platform = ("xplorer-b", "xplorer-c")[i % 2]
        schema = "2.1" if rng.random() < 0.25 else "2.0"
        session_id = f"synth_{seed}_{i:05d}"
        lines = w.startup(ts, platform, schema, session_id)
        for seq in range(1, sizes[i] + 1):
            ts += rng.uniform(20.0, 90.0)
            lines.append(orjson.dumps(w.decision(ts, seq, platform, session_id, schema)))
        ts += 600.0
        path = out_dir / f"audit_{session_id}.jsonl"
        path.write_bytes(b"\n".join(lines) + b"\n")
        paths.append(path)
    return paths


def main() -> None:
    """`python -m bench.synth OUT_DIR N [--seed S] [--files F]`."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("n", type=int)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--files", type=int, default=100)
    a = ap.parse_args()
    paths = write_synthetic_logs(a.out_dir, a.n, a.seed, a.files)
    size = sum(p.stat().st_size for p in paths)
    print(f"{len(paths)} files, {a.n} decisions, {size / 1e6:.1f} MB in {a.out_dir}")


if __name__ == "__main__":
    main()
