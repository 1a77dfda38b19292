"""Shared helpers for the resolver tests: the environment, the digests and the case files."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

from sasctl.digest.load import PromotionEntry, load_digest
from sasctl.env import Environment, Pose, default_env
from sasctl.resolve.resolver import Resolver
from tests.conftest import MEMORY

DATA = Path(__file__).parent / "data"
DIGEST_B = MEMORY / "memory_digest_97241265.json"
DIGEST_A = MEMORY / "memory_digest_a18b610f.json"
# Two Romanian promotions on top of the session-B digest, so negation and Step 0 are exercised
# in both languages.
RO_PROMOTIONS = (
    PromotionEntry(("du-mă la toaletă",), 0, 3),
    PromotionEntry(("du-mă undeva să mă odihnesc",), 9, 3),
)


def env() -> Environment:
    """The bundled FIIR corridor."""
    return default_env()


@cache
def promotions() -> tuple[PromotionEntry, ...]:
    """Session-B digest promotions plus the Romanian test promotions."""
    return load_digest(DIGEST_B).promotions + RO_PROMOTIONS


@cache
def resolver() -> Resolver:
    """A compiled resolver over `promotions()`."""
    return Resolver(env(), promotions())


def cases(name: str) -> list[dict[str, Any]]:
    """Records of a JSONL case file under tests/data/."""
    lines = (DATA / name).read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines if line.strip()]


def pose_of(case: dict[str, Any]) -> Pose | None:
    """The case's pose, if it has one."""
    p = case.get("pose")
    return Pose(*p) if p else None
