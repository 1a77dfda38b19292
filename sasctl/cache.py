"""Content-keyed pickles under `$XDG_CACHE_HOME/sasctl` (default `~/.cache/sasctl`).

What a fleet-sized map costs to parse and index is kept for the next run. A key is the sha256
of the input bytes and of the source of the code that builds from them, so an edited loader or
an upgrade never reads an entry an older one wrote. An entry that is missing, torn or of
another shape is rebuilt; a cache that cannot be written is skipped; `SASCTL_CACHE=0` turns
it off. Entries are this user's own files, read only from their own cache directory.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any

from sasctl.fileio import write_atomic

OFF_VAR = "SASCTL_CACHE"


def cache_dir() -> Path:
    """`$XDG_CACHE_HOME/sasctl`, default `~/.cache/sasctl`."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "sasctl"


def enabled() -> bool:
    """False when `SASCTL_CACHE=0`."""
    return os.environ.get(OFF_VAR, "1") != "0"


def key(parts: tuple[bytes, ...], code: tuple[str, ...]) -> str | None:
    """The sha256 of `parts` (length-prefixed) and of the files in `code` (module sources), or
    None when a source cannot be read (an install without `.py` files: nothing is cached, since
    an entry could not tell which code built it)."""
    import hashlib

    h = hashlib.sha256()
    for name in code:
        try:
            h.update(Path(name).read_bytes())
        except OSError:
            return None
    for p in parts:
        h.update(len(p).to_bytes(8, "little"))
        h.update(p)
    return h.hexdigest()


def _path(kind: str, digest: str) -> Path:
    return cache_dir() / kind / f"{digest}.pickle"


def load(kind: str, digest: str) -> Any | None:
    """The entry stored under `kind`/`digest`, or None (absent, unreadable or torn)."""
    import pickle  # here, not at start-up: only a fleet-sized map is cached

    try:
        data = _path(kind, digest).read_bytes()
        return pickle.loads(data)
    except Exception:  # a torn or foreign file is rebuilt, whatever unpickling raised
        return None


def store(kind: str, digest: str, value: Any) -> None:
    """Keep `value` under `kind`/`digest` (atomically); an unwritable cache is skipped."""
    import pickle

    with contextlib.suppress(OSError, pickle.PicklingError):
        write_atomic(_path(kind, digest), pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
