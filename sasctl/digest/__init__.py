"""The compiled digest: compile from M1..M5, load it fault-tolerantly, hash, diff."""

from sasctl.digest.compile import CompiledDigest, compile_digest, serialize
from sasctl.digest.diff import DigestDiff, diff_files, diff_loaded
from sasctl.digest.load import LoadedDigest, PromotionEntry, load_digest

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
