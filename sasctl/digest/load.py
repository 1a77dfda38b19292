"""Load a compiled digest fault-tolerantly (§5.4): any defect is a warning and no memory."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import orjson

from sasctl.digest.budget import trim_to_budget
from sasctl.fileio import InputRefused, read_capped

# What the navigator keeps: a digest over this many bytes (as sasctl writes JSON) is trimmed by
# the digest's own size rule, least frequent promotions last (`budget.trim_to_budget`).
MAX_DIGEST_BYTES = 1_000_000
# What is read at all (a DoS guard: /dev/zero, a runaway file): beyond it, no memory.
HARD_CAP_BYTES = 64 << 20


@dataclass(frozen=True, slots=True)
class PromotionEntry:
    """One `l3a_promotions_ready` item: instruction examples resolved to one node."""

    examples: tuple[str, ...]
    node_id: int
    frequency: int


@dataclass(frozen=True)
class LoadedDigest:
    """A digest as the navigator sees it. `status` is what the startup record logs."""

    path: Path | None
    status: str  # loaded | none | missing | empty | corrupt | invalid | too_large
    md5: str | None = None
    size_bytes: int | None = None
    promotions: tuple[PromotionEntry, ...] = ()
    top_entities: tuple[dict[str, Any], ...] = ()
    top_patterns: tuple[dict[str, Any], ...] = ()
    global_stats: dict[str, Any] = field(default_factory=dict)
    warning: str | None = None

    @property
    def loaded(self) -> bool:
        """True when memory is in use."""
        return self.status == "loaded"


def _promotion(item: Any) -> PromotionEntry | None:
    if not isinstance(item, dict):
        return None
    examples = item.get("instruction_examples")
    node = item.get("node_id")
    if (
        not isinstance(examples, list)
        or not examples
        or not all(isinstance(e, str) for e in examples)
        or isinstance(node, bool)
        or not isinstance(node, int)
    ):
        return None
    freq = item.get("frequency", 0)
    return PromotionEntry(tuple(examples), node, freq if isinstance(freq, int) else 0)


def startup_memory_empty(md5: str | None, count: int | None, status: str | None) -> bool:
    """True when a startup ran with no memory: no digest, not loaded, or 0 associations."""
    return md5 is None or count == 0 or status not in (None, "loaded")


def load_digest(path: Path | None) -> LoadedDigest:
    """Read a digest; missing, empty, corrupt, wrongly shaped or over 64 MiB gives no memory,
    and one over 1 MB keeps what the size rule keeps (the most frequent promotions)."""
    if path is None:
        return LoadedDigest(None, "none", warning="no digest given: Step 0 (M3 preferences) is off")

    def fail(status: str, why: str, **kw: Any) -> LoadedDigest:
        return LoadedDigest(path, status, warning=f"{path}: {why}; continuing without memory", **kw)

    try:
        blob = read_capped(path, HARD_CAP_BYTES)
    except InputRefused as exc:
        if exc.size is not None:
            return fail("too_large", f"digest is {exc.reason}", size_bytes=exc.size)
        return fail("invalid", f"digest is {exc.reason}")
    except FileNotFoundError:
        return fail("missing", "digest file not found")
    except OSError as exc:
        return fail("missing", f"digest unreadable ({exc.strerror})")
    import hashlib  # OpenSSL's start-up is not paid by a resolve without a digest

    md5 = hashlib.md5(blob).hexdigest()
    if not blob.strip():
        return fail("empty", "digest file is empty", md5=md5, size_bytes=len(blob))
    try:
        doc = orjson.loads(blob)
    except orjson.JSONDecodeError as exc:
        return fail(
            "corrupt", f"digest is not valid JSON ({exc.msg})", md5=md5, size_bytes=len(blob)
        )
    if not isinstance(doc, dict):
        return fail("invalid", "digest is not a JSON object", md5=md5, size_bytes=len(blob))
    raw = doc.get("l3a_promotions_ready", [])
    if not isinstance(raw, list):
        return fail("invalid", "l3a_promotions_ready is not a list", md5=md5, size_bytes=len(blob))
    valid = [x for x in raw if _promotion(x) is not None]
    notes = (
        [f"{len(raw) - len(valid)} malformed promotion(s) ignored"] if len(valid) < len(raw) else []
    )
    # What the navigator keeps of a digest, and so what the budget measures (not, say, a
    # padding key it never reads).
    doc = {k: doc[k] for k in KEPT if k in doc} | {"l3a_promotions_ready": valid}
    if len(blob) > MAX_DIGEST_BYTES:
        doc, trimmed = trim_to_budget(doc, MAX_DIGEST_BYTES, _json_size, promotions_too=True)
        notes.append(_trim_note(len(blob), trimmed, len(valid), doc))
    promotions = tuple(p for p in map(_promotion, doc["l3a_promotions_ready"]) if p is not None)
    ents = doc.get("top_entities", [])
    pats = doc.get("top_patterns", [])
    stats = doc.get("global_stats", {})
    return LoadedDigest(
        path,
        "loaded",
        md5=md5,
        size_bytes=len(blob),
        promotions=promotions,
        top_entities=tuple(e for e in ents if isinstance(e, dict))
        if isinstance(ents, list)
        else (),
        top_patterns=tuple(p for p in pats if isinstance(p, dict))
        if isinstance(pats, list)
        else (),
        global_stats=stats if isinstance(stats, dict) else {},
        warning=f"{path}: {'; '.join(notes)}" if notes else None,
    )


KEPT = ("top_entities", "top_patterns", "l3a_promotions_ready", "global_stats")


def _json_size(doc: dict[str, Any]) -> int:
    # The digest as sasctl's JSON writer lays it out (two-space indent: the published form's
    # size for an ASCII digest), at C speed: trimming bisects over it.
    return len(orjson.dumps(doc, option=orjson.OPT_INDENT_2))


def _trim_note(size: int, trimmed: int, total: int, doc: dict[str, Any]) -> str:
    kept = f"kept the {total - trimmed} most frequent of {total} promotions ({trimmed} trimmed)"
    ents, pats = len(doc.get("top_entities", [])), len(doc.get("top_patterns", []))
    return (
        f"digest is {size} bytes, over the {MAX_DIGEST_BYTES}-byte budget: {kept}, "
        f"{ents} top entities and {pats} top patterns"
    )
