"""`sasctl digest MEMDIR --out FILE`: read the snapshot, compile, write atomically."""

from __future__ import annotations

from pathlib import Path

from sasctl.digest.compile import BUDGET_CHARS, CompiledDigest, compile_digest
from sasctl.digest.memory import read_memory
from sasctl.extract.files import DIGEST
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
