"""Renderers for `sasctl resolve`: one line (or JSON object) per instruction, replay reports."""

from __future__ import annotations

from typing import Any

from sasctl.fileio import dumps_canonical
from sasctl.render import Format, out, print_rows, warn
from sasctl.resolve.batch import ResolveRun
from sasctl.resolve.types import Resolution

COLUMNS = ("instruction", "node_id", "node_name", "method", "step", "reason", "resolve_ms")


def resolution_record(r: Resolution, explain: bool = False) -> dict[str, Any]:
    """The `--format json` object of one resolution."""
    rec: dict[str, Any] = {
        "instruction": r.instruction,
        "node_id": r.node_id,
        "node_name": r.node_name,
        "method": r.method,
        "step": r.step,
        "reason": r.reason,
        "resolve_ms": round(r.resolve_ms, 6),
        "match": r.match,
        "negation_markers": list(r.negation_markers),
        "forbidden_nodes": list(r.forbidden_nodes),
    }
    if r.semantic is not None:
        rec["semantic"] = r.semantic
    if r.rewrite is not None:
        rec["rewrite"] = r.rewrite
    if explain:
        rec["candidates"] = r.candidates
    return rec


def _micro(ms: float) -> str:
    return f"{ms * 1000:.1f} µs" if ms < 1 else f"{ms:.2f} ms"


def resolution_line(r: Resolution) -> str:
    """One human line: instruction -> node (method, step: reason) time."""
    if r.escalated:
        extra = ""
        if r.negation_markers:
            extra = f"; markers {', '.join(r.negation_markers)}"
            if r.forbidden_nodes:
                extra += f"; excludes nodes {', '.join(map(str, r.forbidden_nodes))}"
        return f"{r.instruction} -> escalate to L3b ({r.reason}{extra})  {_micro(r.resolve_ms)}"
    return (
        f"{r.instruction} -> node {r.node_id} {r.node_name} "
        f"({r.method}, step {r.step}: {r.reason})  {_micro(r.resolve_ms)}"
    )


def explain_lines(r: Resolution) -> list[str]:
    """What each step saw, indented under the resolution line."""
    lines = []
    for step, seen in r.candidates.items():
        if step == "semantic":
            lines.extend(semantic_lines(seen))
            continue
        if isinstance(seen, list) and seen and isinstance(seen[0], dict):
            lines.append(f"    {step}:")
            lines.extend(f"      {_kv(item)}" for item in seen)
        else:
            lines.append(f"    {step}: {_kv(seen) if isinstance(seen, dict) else seen}")
    if r.match is not None:
        lines.append(f"    match: {_kv(r.match)}")
    if r.rewrites:
        lines.append(f"    rewritten ({' -> '.join(r.rewrites)}), answered {r.resolved_text!r}")
    return lines


def semantic_lines(info: dict[str, Any]) -> list[str]:
    """The semantic step's top candidates, its bar and why it answered or not."""
    if "target" not in info:  # escalated before scoring ("cb205 not on the map")
        load = info.get("model_load_ms")
        return (
            []
            if load is None
            else [f"    semantic: model loaded in {load:.0f} ms (once per process)"]
        )
    lines = [
        f"    semantic ({info['model_id']}, affordances md5 {info['affordances_md5']}):",
        *(
            f"      {c['score']:.3f}  {c['target']}  nodes {', '.join(map(str, c['nodes'])) or '-'}"
            for c in info.get("top", ())
        ),
        f"      best {info['target']} ({info['phrase']!r}) {info['score']:.3f} vs runner-up"
        f" {info['runner_up']} {info['runner_up_score']:.3f}: margin {info['margin']:.3f}"
        f" (needs score >= {info['threshold']} and margin >= {info['margin_required']})",
    ]
    if "choice" in info:
        lines.append(f"      chose {info['choice']}")
    if "masked" in info:
        lines.append(f"      second place: {_kv(info['masked'])}")
    if "model_load_ms" in info:
        lines.append(f"      model loaded in {info['model_load_ms']:.0f} ms (once per process)")
    return lines


def _kv(d: Any) -> str:
    if not isinstance(d, dict):
        return str(d)
    return ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in d.items())


def show_resolutions(run: ResolveRun, fmt: Format, explain: bool) -> None:
    """Print the batch: one line or JSON object per instruction; warnings on stderr."""
    for w in run.warnings:
        warn(w)
    if fmt is Format.json:
        # One compact object per line: a single answer and a --file batch read the same way.
        text = b"".join(
            dumps_canonical(resolution_record(r, explain)) + b"\n" for r in run.resolutions
        )
        out(text.decode())
        return
    if fmt in (Format.csv, Format.md):
        rows = [resolution_record(r) for r in run.resolutions]
        print_rows(rows, COLUMNS, fmt)
        return
    lines = []
    for r in run.resolutions:
        lines.append(resolution_line(r))
        if explain:
            lines.extend(explain_lines(r))
    out("\n".join(lines) if lines else "(no instructions)")
