"""Replay: re-resolve logged decisions with the digest their startup loaded and compare."""
