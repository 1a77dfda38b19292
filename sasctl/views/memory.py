"""Render the memory commands' results: extract, digest, digest --diff, refresh."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sasctl.audit.dataset import ExportResult
from sasctl.digest.compile import CompiledDigest
from sasctl.digest.diff import DigestDiff
from sasctl.extract.run import ExtractResult
from sasctl.refresh.run import RefreshResult
from sasctl.render import Format, json_text, out, print_rows, warn


def _warn_all(warnings: tuple[str, ...]) -> None:
    for w in warnings:
        warn(w)


def show_extract(r: ExtractResult, fmt: Format) -> None:
    """Files written and records per category."""
    _warn_all(r.warnings)
    if fmt is Format.json:
        out(
            json_text(
                {
                    "out_dir": str(r.out_dir),
                    "logs": r.logs,
                    "decisions": r.decisions,
                    "counts": r.counts,
                    "files": [str(p) for p in r.files],
                    "removed": [str(p) for p in r.removed],
                    "warnings": list(r.warnings),
                    "map": r.map_note,
                }
            )
        )
        return
    rows = [{"file": p.name, "bytes": p.stat().st_size} for p in r.files]
    print_rows(rows, ["file", "bytes"], fmt, title=f"memory written to {r.out_dir}")
    for p in r.removed:
        out(f"removed stale {p.name}")
    c = r.counts
    out(
        f"{r.logs} logs, {r.decisions} decisions -> M1 {c['M1']} POIs, M2 {c['M2']} patterns, "
        f"M3 {c['M3']} instructions ({c['promotions']} ready for promotion), "
        f"M4 {c['M4']} platforms, M5 {c['M5']} tasks"
    )
    out(r.map_note)


def digest_summary(path: Path | None, d: CompiledDigest) -> dict[str, Any]:
    """MD5, size and section counts of a compiled digest."""
    return {
        "path": str(path) if path else None,
        "md5": d.md5,
        "size_bytes": d.size,
        "chars": d.chars,
        "top_entities": d.entities,
        "top_patterns": d.patterns,
        "promotions": d.promotions,
        "generated_at": d.doc["generated_at"],
        "warnings": list(d.warnings),
    }


def show_digest(path: Path, d: CompiledDigest, fmt: Format) -> None:
    """`wrote FILE: md5 ..., N bytes` and the section counts."""
    _warn_all(d.warnings)
    if fmt is Format.json:
        out(json_text(digest_summary(path, d)))
        return
    out(
        f"wrote {path}: md5 {d.md5}, {d.size} bytes "
        f"({d.entities} entities, {d.patterns} patterns, {d.promotions} promotions)"
    )


def _diff_rows(diff: DigestDiff) -> list[dict[str, Any]]:
    return [{"section": c.section, "change": c.kind, "what": c.describe()} for c in diff.changes]


def show_diff(diff: DigestDiff, fmt: Format) -> None:
    """Every change, then a one-line summary."""
    if fmt is Format.json:
        out(json_text(diff.as_dict()))
        return
    if fmt in (Format.csv, Format.md):
        print_rows(_diff_rows(diff), ["section", "change", "what"], fmt, title="digest diff")
        return
    out(f"digest diff: {diff.old_md5 or '(none)'} -> {diff.new_md5 or '(none)'}")
    for c in diff.changes:
        out(f"  {c.describe()}")
    if diff.identical:
        out("identical digests")
    elif not diff.changes:
        out("no content change (bytes differ, e.g. generated_at)")
    else:
        out(", ".join(f"{k.replace('_', ' ')} {n}" for k, n in diff.summary().items()))


def show_refresh(r: RefreshResult, fmt: Format) -> None:
    """What was skipped, backed up and written, the diff, the ledger line."""
    _warn_all(r.warnings)
    for err in r.skipped:
        warn(f"skipped invalid record: {err}")
    if fmt is Format.json:
        out(
            json_text(
                {
                    "memory_dir": str(r.memory_dir),
                    "digest": digest_summary(r.memory_dir / "memory_digest.json", r.digest),
                    "diff": r.diff.as_dict(),
                    "ledger_entry": r.entry,
                    "skipped": [err.as_dict() for err in r.skipped],
                    "backup": str(r.backup) if r.backup else None,
                    "cleaned": [str(p) for p in r.cleaned],
                }
            )
        )
        return
    for p in r.cleaned:
        out(f"removed leftover {p} of an interrupted refresh")
    e = r.entry
    out(
        f"validated {e['logs']} logs: {e['decisions']} decisions used, "
        f"{e['skipped_invalid']} invalid records skipped"
    )
    out(f"backed up previous digest to {r.backup}" if r.backup else "no previous digest")
    out(
        f"digest {r.digest.md5}, {r.digest.size} bytes, {r.digest.promotions} promotions "
        f"(previous {e['previous_md5'] or 'none'})"
    )
    show_diff(r.diff, fmt)
    out(f"ledger: appended to {r.memory_dir / 'refresh_ledger.jsonl'}")


def show_export(r: ExportResult, fmt: Format = Format.table) -> None:
    """One line per skipped record, then what the dataset received (or one JSON object)."""
    for issue in r.issues:
        if issue.error:
            warn(f"skipped: {issue}")
    if fmt is Format.json:
        out(
            json_text(
                {
                    "out": str(r.out),
                    "logs": r.logs,
                    "rows": r.rows,
                    "written": [str(p) for p in r.written],
                    "unchanged": [str(p) for p in r.unchanged],
                    "skipped": sum(1 for i in r.issues if i.error),
                }
            )
        )
        return
    out(
        f"{r.out}: {r.logs} logs, {r.rows['decisions']} decisions, {r.rows['startups']} startups "
        f"-> {len(r.written)} parquet parts written, {len(r.unchanged)} unchanged"
    )
