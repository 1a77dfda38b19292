"""The compiled digest: compile from M1..M5, load fault-tolerantly, hash, diff."""

from sasctl.digest.load import LoadedDigest, PromotionEntry, load_digest

__all__ = ["LoadedDigest", "PromotionEntry", "load_digest"]
