"""Renderers for `sasctl resolve --replay`: agreement per session, every disagreement."""

from __future__ import annotations

from typing import Any

from sasctl.render import Format, json_text, out, print_rows
from sasctl.replay.report import Answer, ReplayEntry, ReplayReport

COLUMNS = ("session", "total", "agree", "disagree", "not_reproducible")


def session_rows(report: ReplayReport) -> list[dict[str, Any]]:
    """One row per session group plus an `all` row."""
    rows: list[dict[str, Any]] = [
        {"session": name, **t.as_dict()} for name, t in report.by_session().items()
    ]
    rows.append(
        {
            "session": "all",
            "total": report.total,
            "agree": report.agree,
            "disagree": report.failures,
            "not_reproducible": report.not_reproducible,
        }
    )
    return rows


def _answer(a: Answer) -> str:
    if a.node_id is None:
        head = a.method
    else:
        head = f"{a.method} -> {a.node_id} {a.node_name or ''}".rstrip()
    if a.reason is not None:
        head += f" (step {a.step}: {a.reason})" if a.step is not None else f" ({a.reason})"
    return head


def _evidence(ev: dict[str, Any]) -> list[str]:
    lines = [f"why: {ev.get('missing_input', '?')}"]
    if "rule" in ev:
        lines.append(f"rule: {ev['rule']} (this log: {ev.get('navigator_version')})")
    if "static_instances" in ev:
        near = ", ".join(
            f"{s['obj_id']} {s['distance_m']:.2f} m" for s in ev["static_instances"][:3]
        )
        lines.append(f"static {ev['class']} from the logged pose {ev['start_pose']}: {near}")
    if "logged_node_distance_m" in ev:
        hosts = "hosts" if ev["logged_node_hosts_static_instance"] else "hosts no"
        lines.append(
            f"the logged node is {ev['logged_node_distance_m']:.2f} m from the pose and"
            f" {hosts} static {ev['class']}"
        )
    for p in ev.get("session_prompts", []):
        n = p["nearest_yolo"]
        lines.append(
            f"saved prompt {p['prompt']} (robot at {p['robot_pose_xy']}): nearest YOLO"
            f" {ev['class']} {n['obj_id']!r} -> node {n['node_id']} at {n['distance_m']} m"
        )
    return lines


def entry_lines(e: ReplayEntry) -> list[str]:
    """A disagreement: where, what was logged, what replay gives, and why."""
    lines = [
        f"  {e.where}  {e.instruction!r}",
        f"      logged   {_answer(e.logged)}",
        f"      replayed {_answer(e.replayed)}",
    ]
    if e.evidence:
        lines.extend(f"      {line}" for line in _evidence(e.evidence))
    lines.extend(f"      note: {n}" for n in e.notes)
    return lines


def show_replay(report: ReplayReport, fmt: Format) -> None:
    """Print a replay report in the requested format."""
    if fmt is Format.json:
        out(json_text(report.as_dict()))
        return
    if fmt in (Format.csv, Format.md):
        print_rows(session_rows(report), COLUMNS, fmt, title="replay agreement by session")
        return
    print_rows(session_rows(report), COLUMNS, fmt, title="replay agreement by session")
    lines: list[str] = []
    for verdict, title in (
        ("disagree", "disagreements"),
        ("not_reproducible", "not reproducible from the log"),
    ):
        picked = [e for e in report.entries if e.verdict == verdict]
        lines.append(f"{title} ({len(picked)}):")
        for e in picked:
            lines.extend(entry_lines(e))
    notes = [(e, n) for e in report.entries if e.verdict == "agree" for n in e.notes]
    if notes:
        lines.append(f"notes on agreeing decisions ({len(notes)}):")
        lines.extend(f"  {e.where}: {n}" for e, n in notes)
    for md5, src in sorted(report.digests.items()):
        lines.append(f"digest {md5}: {src}")
    reproducible = report.total - report.not_reproducible
    lines.append(
        f"{report.agree}/{reproducible} reproducible decisions agree "
        f"({report.total} replayed, {report.not_reproducible} not reproducible from the log)"
    )
    out("\n".join(lines))
