"""`sasctl resolve` without the typer layer: read instructions, build one resolver, resolve."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from sasctl.digest.load import LoadedDigest, load_digest
from sasctl.env import Pose, load_env
from sasctl.errors import UsageError, located, opt
from sasctl.resolve.resolver import Resolver, memory_warnings, wants_semantic
from sasctl.resolve.types import Cascade, Resolution


@dataclass(frozen=True, slots=True)
class ResolveRun:
    """The answers for a batch of instructions and the warnings met on the way."""

    resolutions: tuple[Resolution, ...]
    digest: LoadedDigest
    warnings: tuple[str, ...]


def read_instructions(path: Path) -> list[str]:
    """One instruction per line (`-`: stdin); blank lines and lines starting with '#' skipped."""
    try:
        blob = sys.stdin.buffer.read() if str(path) == "-" else path.read_bytes()
    except FileNotFoundError:
        raise UsageError(located(path, "no such file")) from None
    except OSError as exc:
        raise UsageError(located(path, f"cannot read ({exc.strerror})")) from None
    out: list[str] = []
    for no, raw in enumerate(blob.splitlines(), 1):
        try:
            line = raw.decode("utf-8").strip()
        except UnicodeDecodeError as exc:
            raise UsageError(
                located(path, f"not UTF-8 (byte {exc.start}); save the file as UTF-8", line=no)
            ) from None
        if line and not line.startswith("#"):
            out.append(line)
    return out


def check_threshold(threshold: float | None) -> float | None:
    """A Jaccard threshold must lie in (0, 1]."""
    if threshold is not None and not (0.0 < threshold <= 1.0):
        raise UsageError(f"{opt('threshold')}: {threshold} is not in (0, 1]")
    return threshold


def run_resolve(
    instructions: list[str],
    pose: Pose | None,
    digest_path: Path | None,
    env_dir: Path | None,
    threshold: float | None,
    explain: bool = False,
    cascade: Cascade | None = None,
) -> ResolveRun:
    """Resolve each instruction with one resolver over the environment and digest."""
    env = load_env(env_dir)
    digest = load_digest(digest_path)
    resolver = Resolver.from_digest(
        env, digest, check_threshold(threshold), semantic=wants_semantic(env, cascade)
    )
    warnings = (*env.notes, *memory_warnings(digest, resolver))
    return ResolveRun(tuple(resolver.resolve_all(instructions, pose, explain)), digest, warnings)
