"""Content-keyed pickles under `$XDG_CACHE_HOME/sasctl` (default `~/.cache/sasctl`).

What a fleet-sized map costs to parse and index is kept for the next run. A key is the sha256
of the input bytes and of the source of the code that builds from them, so an edited loader or
an upgrade never reads an entry an older one wrote. An entry that is missing, torn or of
another shape is rebuilt; a cache that cannot be written is skipped; `SASCTL_CACHE=0` turns
it off. Entries are this user's own files, read only from their own cache directory.

The cache is bounded: each kind keeps its `KEEP` most recently used entries (a hit touches its
entry), so editing a map again and again, or trying many maps, never fills the disk; the
older entries are removed when a new one is stored.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any

from sasctl.fileio import write_atomic

OFF_VAR = "SASCTL_CACHE"
KEEP = 8  # entries a kind keeps (a 100k-node map's is ~40 MB)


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

    path = _path(kind, digest)
    try:
        value = pickle.loads(path.read_bytes())
    except Exception:  # a torn or foreign file is rebuilt, whatever unpickling raised
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # recently used: the last to be evicted
    return value


def store(kind: str, digest: str, value: Any) -> None:
    """Keep `value` under `kind`/`digest` (atomically); an unwritable cache is skipped."""
    import pickle

    with contextlib.suppress(OSError, pickle.PicklingError):
        write_atomic(_path(kind, digest), pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
        _evict(kind)


def _evict(kind: str) -> None:
    """Remove all but the `KEEP` most recently used entries of `kind` (ties: by name, so two
    runs agree); entries another process removes first are skipped."""
    entries = []
    for path in (cache_dir() / kind).glob("*.pickle"):
        with contextlib.suppress(OSError):
            entries.append((path.stat().st_mtime_ns, path.name, path))
    entries.sort(reverse=True)
    for _, _, path in entries[KEEP:]:
        with contextlib.suppress(OSError):
            path.unlink()
