"""The baseline for bench_extract: a plain pure-Python extractor (json.loads per line, dicts).

It computes what `sasctl extract` computes (M1 with position distributions, M2, M3, M4, M5)
the way a script would, one record at a time, and writes the same JSONL files; a test checks
that its M1 and M3 equal the polars extractor's on the dataset, so the comparison is fair.
It reuses the tokeniser and the M2 clustering (pure Python) rather than re-implementing them.
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

from sasctl.audit.discover import discover
from sasctl.env import Environment, Promotion
from sasctl.extract import m2 as m2_rules
from sasctl.extract.m1 import confidence_label
from sasctl.extract.m3 import MAX_EXAMPLES, RESOLVED
from sasctl.text import instruction_key

SCORE = {"HIGH": 1.0, "MEDIUM": 0.5}


def _r(v: float | None, digits: int = 2) -> float | None:
    return None if v is None else round(v, digits)


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def _int(v: Any) -> int | None:
    return v if isinstance(v, int) and not isinstance(v, bool) else None


def _str(v: Any) -> str | None:
    return v if isinstance(v, str) else None


def _d(v: Any) -> dict[str, Any]:
    return v if isinstance(v, dict) else {}


def read(paths: list[str | Path]) -> tuple[list[dict[str, Any]], dict[str, dict[str, Any]]]:
    """Decisions (flattened dicts, in time order) and each platform's latest startup."""
    decisions: list[dict[str, Any]] = []
    startups: dict[str, dict[str, Any]] = {}
    for path in discover(paths):
        with open(path, encoding="utf-8", errors="replace") as fh:
            for no, line in enumerate(fh, 1):
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if not isinstance(rec, dict):
                    continue
                kind = rec.get("_type")
                if kind == "navigator_startup":
                    p = _str(rec.get("platform_id"))
                    ts = _num(rec.get("timestamp"))
                    if p is not None:
                        old = startups.get(p)
                        if old is None or (ts or 0.0) >= (_num(old.get("timestamp")) or 0.0):
                            startups[p] = rec
                elif kind == "decision":
                    c = _d(rec.get("confirmation"))
                    objects = _d(c.get("payload")).get("identified_objects")
                    decisions.append(
                        {
                            "file": str(path),
                            "line": no,
                            "timestamp": _num(rec.get("timestamp")),
                            "platform": _str(rec.get("platform_id")) or "unknown",
                            "seq": _int(rec.get("_seq")),
                            "instruction": _str(rec.get("instruction")),
                            "method": _str(rec.get("resolution_method")),
                            "node": _int(rec.get("node_id")),
                            "node_name": _str(rec.get("node_name")),
                            "outcome": _str(rec.get("nav_outcome")),
                            "reroutes": _int(rec.get("reroute_count")),
                            "allowed": _d(rec.get("validation")).get("allowed"),
                            "nav_s": _num(_d(rec.get("timing")).get("nav_total_s")),
                            "vlm_ms": _num(_d(rec.get("timing")).get("vlm_ms")),
                            "conf_method": _str(c.get("confirmation_method")),
                            "sig": _str(c.get("signature_type")),
                            "confirmed": c.get("confirmed"),
                            "confidence": _str(c.get("confidence")),
                            "scene": _str(c.get("scene_context")),
                            "conf_parse": _str(c.get("parse_status")),
                            "vlm_parse": _str(_d(rec.get("vlm_response")).get("parse_status")),
                            "objects": objects if isinstance(objects, list) else [],
                        }
                    )
    decisions.sort(
        key=lambda d: (d["timestamp"] is None, d["timestamp"] or 0.0, d["file"], d["line"])
    )
    return decisions, startups


def m1(
    decisions: list[dict[str, Any]], env: Environment, by_platform: bool
) -> list[dict[str, Any]]:
    """M1, one loop over the decisions."""
    visits: Counter[int] = Counter()
    confirmed: Counter[int] = Counter()
    nav: dict[int, list[float]] = defaultdict(list)
    score: dict[int, float] = defaultdict(float)
    last: dict[int, float] = {}
    plat: dict[int, Counter[str]] = defaultdict(Counter)
    plat_ok: dict[int, Counter[str]] = defaultdict(Counter)
    seen: dict[int, Counter[tuple[str, str]]] = defaultdict(Counter)
    for d in decisions:
        n = d["node"]
        if n is None:
            continue
        visits[n] += 1
        ok = d["confirmed"] is True
        confirmed[n] += ok
        if d["nav_s"] is not None and d["nav_s"] > 0:
            nav[n].append(d["nav_s"])
        score[n] += SCORE.get(d["confidence"] or "", 0.0)
        if d["timestamp"] is not None:
            last[n] = max(last.get(n, d["timestamp"]), d["timestamp"])
        plat[n][d["platform"]] += 1
        plat_ok[n][d["platform"]] += ok
        for o in d["objects"]:
            if isinstance(o, dict):
                label, pos = _str(o.get("label")), _str(o.get("position"))
                if label is not None and pos is not None and label.strip():
                    seen[n][(label.lower().strip(), pos)] += 1
    out = []
    for p in env.pois:
        n = p.nearest_node_id
        v = visits[n]
        rec: dict[str, Any] = {
            "obj_id": p.obj_id,
            "class_name": p.class_name,
            "category": p.category,
            "visual_signature_type": p.visual_signature_type,
            "nearest_node_id": n,
            "coordinates": [p.x, p.y],
            "attributes": p.attributes,
            "visit_count": v,
            "success_rate": _r(confirmed[n] / v) if v else None,
            "mean_nav_time_s": _r(sum(nav[n]) / len(nav[n])) if nav[n] else None,
            "mean_confidence": confidence_label(score[n] / v) if v else None,
            "position_distribution": {},
            "last_observed": last.get(n),
            "unreliable": v < 2,
        }
        for (label, pos), c in sorted(seen[n].items()):
            if label in p.class_name.lower():
                rec["position_distribution"][pos] = rec["position_distribution"].get(pos, 0) + c
        if by_platform:
            rec["visit_count_by_platform"] = dict(sorted(plat[n].items()))
            rec["success_rate_by_platform"] = {
                k: _r(plat_ok[n][k] / c) for k, c in sorted(plat[n].items())
            }
        out.append(rec)
    return out


def m3(decisions: list[dict[str, Any]], promotion: Promotion) -> list[dict[str, Any]]:
    """M3, one loop to group by key, one per key to decide."""
    keys: dict[str, str] = {}
    groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for d in decisions:
        text, n = d["instruction"], d["node"]
        if (
            text is None
            or n is None
            or n < 0
            or d["method"] not in RESOLVED
            or d["allowed"] is False
        ):
            continue
        key = keys.get(text)
        if key is None:
            key = keys[text] = " ".join(instruction_key(text))
        if key:
            groups[key].append(d)
    rows = []
    for key, ds in groups.items():
        nodes = Counter(d["node"] for d in ds)
        dominant, dom_n = min(nodes.items(), key=lambda kv: (-kv[1], kv[0]))
        l3b = sum(1 for d in ds if d["node"] == dominant and d["method"] == "L3b_vlm")
        freq = len(ds)
        consistency = dom_n / freq
        stamps = [d["timestamp"] for d in ds if d["timestamp"] is not None]
        examples = sorted({d["instruction"] for d in ds}, key=lambda t: (len(t), t))
        rows.append(
            (
                (-freq, min(stamps) if stamps else float("inf"), key),
                {
                    "instruction_key": key.split(),
                    "instruction_examples": examples[:MAX_EXAMPLES],
                    "resolved_node_id": dominant,
                    "frequency": freq,
                    "consistency": _r(consistency),
                    "method_distribution": dict(sorted(Counter(d["method"] for d in ds).items())),
                    "last_resolution_method": ds[-1]["method"],
                    "last_seen": max(stamps) if stamps else None,
                    "ready_for_l3a_promotion": freq >= promotion.min_frequency
                    and consistency >= promotion.min_consistency
                    and l3b >= promotion.min_l3b,
                },
            )
        )
    return [r for _, r in sorted(rows, key=lambda kv: kv[0])]


def m2(decisions: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """M2 with the extractor's own clustering rule."""
    by_node: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for d in decisions:
        if d["node"] is not None and d["scene"] is not None and d["conf_method"] != "pose_based":
            by_node[d["node"]].append(d)
    out: list[tuple[tuple[float, int, int], dict[str, Any]]] = []
    for node in sorted(by_node):
        obs = by_node[node]
        sets: dict[frozenset[str], list[dict[str, Any]]] = {}
        for d in obs:
            kw = m2_rules.keywords(d["scene"])
            if kw:
                sets.setdefault(kw, []).append(d)
        order = list(sets)
        for c in sorted(set(assign := m2_rules._cluster(order))):
            members = [d for kw, a in zip(order, assign, strict=True) if a == c for d in sets[kw]]
            members.sort(key=lambda d: (d["timestamp"] or 0.0, d["file"], d["line"]))
            conf = len(members) / len(obs)
            if len(members) < m2_rules.MIN_OBSERVATIONS or conf < m2_rules.MIN_CONFIDENCE:
                continue
            words = m2_rules._description(
                [(kw, len(sets[kw])) for kw, a in zip(order, assign, strict=True) if a == c]
            )
            lead = next(kw for kw, a in zip(order, assign, strict=True) if a == c)
            pattern = {
                "pattern_id": f"pattern_node{node}_c{c}",
                "node_id": node,
                "description": " ".join(words),
                "keywords": words,
                "sample_text": sets[lead][0]["scene"],
                "confidence": _r(conf),
                "observations": len(members),
                "total_visits": len(obs),
                "evidence_seqs": [d["seq"] for d in members if d["seq"] is not None],
                "last_updated": max(d["timestamp"] or 0.0 for d in members),
            }
            out.append(((-conf, node, c), pattern))
    return [p for _, p in sorted(out, key=lambda kv: kv[0])]


def m5(decisions: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """M5, one summary per decision."""
    out = []
    for d in decisions:
        flags = []
        if d["vlm_parse"] not in (None, "ok") or d["conf_parse"] not in (None, "ok"):
            flags.append("vlm_parse_error")
        if d["confirmed"] is False:
            flags.append("confirmation_failed")
        if (d["reroutes"] or 0) > 0:
            flags.append("rerouted")
        if d["allowed"] is False:
            flags.append("validation_blocked")
        if d["method"] == "escalated":
            flags.append("escalation_failed")
        out.append(
            {
                "timestamp": d["timestamp"],
                "platform_id": d["platform"],
                "instruction": d["instruction"],
                "resolution_method": d["method"],
                "node_id": d["node"],
                "node_name": d["node_name"],
                "outcome": d["outcome"],
                "duration_s": d["nav_s"],
                "vlm_ms": d["vlm_ms"],
                "confirmed": d["confirmed"] if isinstance(d["confirmed"], bool) else None,
                "confidence": d["confidence"],
                "confirmation_method": d["conf_method"],
                "signature_type": d["sig"],
                "anomalies": flags,
            }
        )
    return out


def m4(startups: dict[str, dict[str, Any]], env: Environment) -> list[dict[str, Any]]:
    """M4, the latest startup of each platform."""
    return [
        {
            "platform": p,
            "navigator_version": s.get("version"),
            "audit_schema_version": s.get("audit_schema_version"),
            "vlm_model": s.get("vlm_model"),
            "pose_based_radius_m": s.get("pose_based_radius_m"),
            "context_server": s.get("context_server"),
            "static_objects_count": len(env.pois),
            "pois_classified_count": sum(1 for q in env.pois if q.visual_signature_type),
            "signature_distribution": dict(Counter(q.visual_signature_type for q in env.pois)),
            "category_distribution": dict(Counter(q.category for q in env.pois)),
            "memory_loaded": s.get("memory_loaded"),
            "m3_preferences_count": s.get("m3_preferences_count"),
            "last_startup": s.get("timestamp"),
        }
        for p, s in sorted(startups.items())
    ]


def extract_baseline(
    paths: list[str | Path], env: Environment, by_platform: bool = True
) -> dict[str, list[dict[str, Any]]]:
    """All five categories, pure Python."""
    decisions, startups = read(paths)
    return {
        "M1_environment": m1(decisions, env, by_platform),
        "M2_temporal_patterns": m2(decisions),
        "M3_operator_preferences": m3(decisions, env.policy.promotion),
        "M4_platform_capabilities": m4(startups, env),
        "M5_task_history": m5(decisions),
    }


def write_baseline(memory: dict[str, list[dict[str, Any]]], out_dir: Path) -> None:
    """One JSONL file per category (json.dumps, sorted keys)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, records in memory.items():
        with open(out_dir / f"{name}.jsonl", "w", encoding="utf-8") as fh:
            for r in records:
                fh.write(json.dumps(r, sort_keys=True, separators=(",", ":")) + "\n")
