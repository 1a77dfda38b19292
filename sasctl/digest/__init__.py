"""The compiled digest: compile from M1..M5, load it fault-tolerantly, hash, diff.

Names load on first use (PEP 562) so that `load_digest`, which every navigator start calls,
does not import polars with the compiler.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sasctl.lazy import lazy_exports

if TYPE_CHECKING:
    from sasctl.digest.compile import CompiledDigest, compile_digest, serialize
    from sasctl.digest.diff import DigestDiff, diff_files, diff_loaded
    from sasctl.digest.load import LoadedDigest, PromotionEntry, load_digest

_HOME = {
    "CompiledDigest": "compile",
    "compile_digest": "compile",
    "serialize": "compile",
    "DigestDiff": "diff",
    "diff_files": "diff",
    "diff_loaded": "diff",
    "LoadedDigest": "load",
    "PromotionEntry": "load",
    "load_digest": "load",
}
__all__ = [
    "CompiledDigest",
    "DigestDiff",
    "LoadedDigest",
    "PromotionEntry",
    "compile_digest",
    "diff_files",
    "diff_loaded",
    "load_digest",
    "serialize",
]

__getattr__ = lazy_exports(__name__, _HOME)
