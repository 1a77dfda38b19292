"""The pool's worker server imports this first, before polars (audit/pool.py).

Each worker process is already one of the `--jobs` cores, so polars runs one thread in it
(unless POLARS_MAX_THREADS says otherwise): a thread per core in every worker oversubscribed the
cores, and reading 160 MB of logs took ~8% more CPU with two polars threads than with one.
polars reads the variable once, when it is imported.
"""

from __future__ import annotations

import os

os.environ.setdefault("POLARS_MAX_THREADS", "1")
