"""The refresh procedure of §5.6, built so that an interruption loses nothing.

Everything new is built in a staging sibling of the memory directory: the files of the
current directory that extraction does not regenerate (backups, the ledger, anything the user
put there) are copied in, then the backup, the new M1..M5, the digest and the ledger entry are
written there; only then does one swap put it in place. Until the swap the memory directory is
untouched; after it, it is complete.
"""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import polars as pl

from sasctl.audit import AuditLog, read_logs
from sasctl.audit.validate import RecordError, validate_paths
from sasctl.digest.compile import CompiledDigest, compile_digest
from sasctl.digest.diff import DigestDiff, diff_loaded
from sasctl.digest.load import LoadedDigest, load_digest
from sasctl.env import Environment
from sasctl.errors import EXIT_INVALID, SasctlError, UsageError
from sasctl.extract.files import DIGEST, LEDGER, MemoryFormat, is_memory_file
from sasctl.extract.model import ExtractOptions
from sasctl.extract.run import extract_memory
from sasctl.extract.write import write_memory
from sasctl.fileio import write_atomic
from sasctl.refresh.ledger import append_entry
from sasctl.refresh.swap import leftovers, staging_dir, swap_dirs

BACKUPS = "backups"
SHOW_ERRORS = 3


class InvalidLogsError(SasctlError):
    """Validation found invalid records and `--skip-invalid` was not given."""

    exit_code = EXIT_INVALID


@dataclass(frozen=True)
class RefreshResult:
    """What a refresh did."""

    memory_dir: Path
    digest: CompiledDigest
    diff: DigestDiff
    entry: dict[str, Any]
    skipped: tuple[RecordError, ...] = field(default=())
    backup: Path | None = None
    cleaned: tuple[Path, ...] = field(default=())
    warnings: tuple[str, ...] = field(default=())


def _validate(paths: list[str | Path], skip_invalid: bool) -> list[RecordError]:
    report = validate_paths(paths)
    errors = [e for f in report.files for e in f.errors]
    if errors and not skip_invalid:
        shown = "; ".join(str(e) for e in errors[:SHOW_ERRORS])
        more = f" (and {len(errors) - SHOW_ERRORS} more)" if len(errors) > SHOW_ERRORS else ""
        raise InvalidLogsError(
            f"{len(errors)} invalid record(s): {shown}{more}; memory left unchanged "
            "(fix the logs, or pass --skip-invalid to refresh without those records)"
        )
    return errors


def _without(log: AuditLog, errors: list[RecordError]) -> AuditLog:
    """The log minus the records validation rejected (lines that were no record are gone)."""
    bad = pl.DataFrame(
        {"file": [e.file for e in errors], "line": [e.line for e in errors]},
        schema={"file": pl.String, "line": pl.Int64},
    ).unique()
    return replace(
        log,
        decisions=log.decisions.join(bad, on=["file", "line"], how="anti", maintain_order="left"),
        startups=log.startups.join(bad, on=["file", "line"], how="anti", maintain_order="left"),
    )


def _carry_over(memory_dir: Path, stage: Path) -> None:
    """Copy what extraction does not regenerate into the staging directory."""
    if not memory_dir.is_dir():
        return
    for p in sorted(memory_dir.iterdir()):
        if is_memory_file(p) or p.name == DIGEST:
            continue
        if p.is_dir():
            shutil.copytree(p, stage / p.name, symlinks=True)
        else:
            shutil.copy2(p, stage / p.name, follow_symlinks=False)


def _backup(old: LoadedDigest, stage: Path) -> Path | None:
    if old.path is None or not old.path.is_file():
        return None
    data = old.path.read_bytes()
    name = f"memory_digest_{hashlib.md5(data).hexdigest()[:8]}.json"
    target = stage / BACKUPS / name
    if not target.exists():
        write_atomic(target, data)
    return Path(BACKUPS) / name


def _platforms(log: AuditLog, given: tuple[str, ...] | None) -> tuple[str, ...]:
    # refresh_memory.sh always demultiplexed by platform: default to every platform seen.
    if given is not None:
        return given
    ids = log.startups["platform_id"].drop_nulls().unique().sort().to_list()
    return tuple(ids)


def refresh(
    paths: Iterable[str | Path],
    memory_dir: Path,
    env: Environment,
    options: ExtractOptions,
    skip_invalid: bool = False,
) -> RefreshResult:
    """Refresh `memory_dir` from the logs under `paths`; the old state survives any failure."""
    if memory_dir.exists() and not memory_dir.is_dir():
        raise UsageError(f"{memory_dir}: --memory must be a directory (it is a file)")
    paths = list(paths)
    errors = _validate(paths, skip_invalid)
    log = read_logs(paths)
    if errors:
        log = _without(log, errors)
    cleaned = tuple(leftovers(memory_dir))
    for p in cleaned:
        shutil.rmtree(p, ignore_errors=True)
    digest_path = memory_dir / DIGEST
    old = load_digest(digest_path)
    stage = staging_dir(memory_dir)
    try:
        _carry_over(memory_dir, stage)
        backup = _backup(old, stage)
        opts = replace(options, platforms=_platforms(log, options.platforms))
        memory = extract_memory(log, env, opts)
        write_memory(memory, stage, MemoryFormat.jsonl)
        compiled = compile_digest(memory)
        write_atomic(stage / DIGEST, compiled.data)
        diff = diff_loaded(old, load_digest(stage / DIGEST))
        entry = {
            "md5": compiled.md5,
            "size_bytes": compiled.size,
            "previous_md5": old.md5,
            "generated_at": compiled.doc["generated_at"],
            "logs": len(log.files),
            "decisions": log.decisions.height,
            "skipped_invalid": len(errors),
            "promotions": compiled.promotions,
            "changes": diff.summary(),
            "backup": str(backup) if backup else None,
        }
        append_entry(stage / LEDGER, entry)
        swap_dirs(stage, memory_dir)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return RefreshResult(
        memory_dir,
        compiled,
        diff,
        entry,
        tuple(errors),
        memory_dir / backup if backup else None,
        cleaned,
        memory.warnings + compiled.warnings,
    )
