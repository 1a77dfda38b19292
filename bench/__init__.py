"""Benchmarks (`make bench`): each `bench_*.py` module measures sasctl against a baseline."""
