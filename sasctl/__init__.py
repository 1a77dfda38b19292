"""sasctl: the Semantic Autonomy Stack toolkit (resolve, run, validate, extract, digest, stats)."""

__version__ = "0.1.0"
