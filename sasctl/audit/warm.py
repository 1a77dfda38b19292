"""Start the reader's worker server before the reading command imports what it needs.

A `--jobs` read forks its workers from a server that imports polars, pyarrow and the reader
(~0.4 s on this machine) when the pool starts (audit/pool.py). Started by `start_readers` as a
command begins, those imports run on the other core while this process imports the same
modules and loads the map, and the first worker is ready when the reading starts instead of
0.4 s into it. Light on purpose: only the standard library and the pool are imported here.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from sasctl.audit.pool import POOL_MIN_BYTES, check_jobs, prestart
from sasctl.errors import UsageError

READER = "sasctl.audit.reader"  # the module of the reader's worker functions


def likely_pooled(paths: Iterable[str | Path], least: int = POOL_MIN_BYTES) -> bool:
    """Whether the regular files under `paths` hold at least `least` bytes (stops as soon as
    they do). An estimate of the reader's choice: it counts only audit logs, so this may say
    yes for input the reader then reads here (a server started for nothing, ended at exit)."""
    seen = 0
    for raw in paths:
        p = Path(raw)
        try:
            if p.is_file():
                seen += p.stat().st_size
            elif p.is_dir():
                for root, _, names in os.walk(p):
                    for name in names:
                        try:
                            seen += os.stat(os.path.join(root, name)).st_size
                        except OSError:
                            continue
                        if seen >= least:
                            return True
        except OSError:
            continue
        if seen >= least:
            return True
    return False


def start_readers(paths: Iterable[str | Path], jobs: int | None) -> bool:
    """Start the reader's worker server now when reading `paths` with `jobs` will use one
    (see the module docstring); whether it did. Bad `jobs` is left for the command to report."""
    try:
        jobs = check_jobs(jobs)
    except UsageError:  # the command reports it where it checks its options
        return False
    if jobs <= 1 or not likely_pooled(paths):
        return False
    return prestart([READER])
