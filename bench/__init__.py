"""Benchmarks (`make bench`): each `bench_*.py` module compares sasctl with a baseline."""
