"""sasctl.cache: entries round-trip, torn ones are rebuilt, and each kind is bounded (LRU)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sasctl import cache


@pytest.fixture(autouse=True)
def _home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    return tmp_path


def _age(kind: str, digest: str, seconds: int) -> None:
    path = cache.cache_dir() / kind / f"{digest}.pickle"
    os.utime(path, ns=(seconds * 10**9, seconds * 10**9))


def test_round_trip_and_a_torn_entry_is_a_miss() -> None:
    cache.store("maps", "a", {"x": [1, 2]})
    assert cache.load("maps", "a") == {"x": [1, 2]}
    (cache.cache_dir() / "maps" / "a.pickle").write_bytes(b"\x80\x05torn")
    assert cache.load("maps", "a") is None
    assert cache.load("maps", "never") is None


def test_each_kind_keeps_its_most_recently_used_entries(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cache, "KEEP", 3)
    for i in range(3):
        cache.store("maps", f"m{i}", i)
        _age("maps", f"m{i}", 1000 + i)  # m0 oldest
    cache.store("labels", "l0", 0)
    assert cache.load("maps", "m0") == 0  # a hit makes m0 the most recently used
    cache.store("maps", "m3", 3)  # one too many: the least recently used (m1) goes
    left = sorted(p.stem for p in (cache.cache_dir() / "maps").iterdir())
    assert left == ["m0", "m2", "m3"]
    assert cache.load("labels", "l0") == 0  # another kind is not touched


def test_an_unwritable_cache_is_skipped(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    cache.store("maps", "a", 1)  # no error
    assert cache.load("maps", "a") is None
