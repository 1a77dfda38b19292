"""`sasctl digest MEMDIR --out FILE`: read the snapshot, compile, write atomically."""

from __future__ import annotations

from pathlib import Path

from sasctl.digest.budget import BUDGET_CHARS
from sasctl.digest.compile import CompiledDigest, compile_digest
from sasctl.digest.diff import DigestDiff, diff_files
from sasctl.errors import UsageError, opt
from sasctl.extract.files import DIGEST
from sasctl.extract.read import read_memory
from sasctl.fileio import write_atomic


def digest_memory(
    memory_dir: Path,
    out: Path | None = None,
    generated_at: str | None = None,
    budget: int = BUDGET_CHARS,
) -> tuple[Path, CompiledDigest]:
    """Compile the digest of `memory_dir` and write it (default `memory_dir/memory_digest.json`)."""
    compiled = compile_digest(read_memory(memory_dir), generated_at, budget)
    target = out if out is not None else memory_dir / DIGEST
    write_atomic(target, compiled.data)
    return target, compiled


def digest_or_diff(
    memory_dir: Path | None,
    out: Path | None,
    diff: tuple[Path, Path] | None,
    generated_at: str | None,
    budget: int,
) -> tuple[Path, CompiledDigest] | DigestDiff:
    """`sasctl digest`: compile MEMDIR, or with `--diff OLD NEW` compare two digest files."""
    if diff is not None:
        if memory_dir is not None or out is not None:
            raise UsageError(
                f"{opt('diff')} OLD NEW compares two files: "
                f"give no {opt('memory')} and no {opt('out')}"
            )
        return diff_files(*diff)
    if memory_dir is None:
        raise UsageError(f"give a memory directory ({opt('memory')} DIR) or {opt('diff')} OLD NEW")
    if budget <= 0:
        raise UsageError(f"{opt('budget')} {budget}: must be a positive number of characters")
    return digest_memory(memory_dir, out, generated_at, budget)
