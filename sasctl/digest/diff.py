"""Compare two digests: promotions added, removed and changed; entity and pattern changes."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sasctl.digest.load import LoadedDigest, PromotionEntry, load_digest
from sasctl.errors import DigestError


@dataclass(frozen=True, slots=True)
class Change:
    """One difference: what (`section`, `key`), how (`kind`), and the before/after values."""

    section: str  # promotions | entities | patterns | global_stats
    kind: str  # added | removed | changed
    key: str
    before: dict[str, Any] | None = None
    after: dict[str, Any] | None = None

    def describe(self) -> str:
        """One line, e.g. `promotions changed: 'go to ...': node_id 14 -> 15`."""
        if self.kind != "changed" or self.before is None or self.after is None:
            values = self.after or self.before or {}
            shown = ", ".join(f"{k} {v!r}" for k, v in values.items() if k != "examples")
            return f"{self.section} {self.kind}: {self.key}: {shown}"
        deltas = ", ".join(
            f"{k} {self.before.get(k)!r} -> {self.after.get(k)!r}"
            for k in sorted(set(self.before) | set(self.after))
            if self.before.get(k) != self.after.get(k)
        )
        return f"{self.section} changed: {self.key}: {deltas}"


@dataclass(frozen=True)
class DigestDiff:
    """Everything that differs between OLD and NEW."""

    old_md5: str | None
    new_md5: str | None
    changes: tuple[Change, ...] = field(default=())

    @property
    def identical(self) -> bool:
        """Same bytes."""
        return self.old_md5 == self.new_md5

    def count(self, section: str, kind: str) -> int:
        """How many changes of one kind in one section."""
        return sum(1 for c in self.changes if c.section == section and c.kind == kind)

    def summary(self) -> dict[str, int]:
        """Counts by section and kind (only the non-zero ones)."""
        out: dict[str, int] = {}
        for c in self.changes:
            k = f"{c.section}_{c.kind}"
            out[k] = out.get(k, 0) + 1
        return dict(sorted(out.items()))

    def as_dict(self) -> dict[str, Any]:
        """The `--format json` object."""
        return {
            "old_md5": self.old_md5,
            "new_md5": self.new_md5,
            "identical": self.identical,
            "summary": self.summary(),
            "changes": [
                {
                    "section": c.section,
                    "kind": c.kind,
                    "key": c.key,
                    "before": c.before,
                    "after": c.after,
                }
                for c in self.changes
            ],
        }


def _promotion(p: PromotionEntry) -> dict[str, Any]:
    return {"node_id": p.node_id, "frequency": p.frequency, "examples": list(p.examples)}


def _section(
    name: str, old: dict[str, dict[str, Any]], new: dict[str, dict[str, Any]]
) -> list[Change]:
    changes = [Change(name, "removed", k, before=old[k]) for k in old if k not in new]
    changes += [Change(name, "added", k, after=new[k]) for k in new if k not in old]
    changes += [
        Change(name, "changed", k, before=old[k], after=new[k])
        for k in new
        if k in old and old[k] != new[k]
    ]
    return changes


def _promotions(old: LoadedDigest, new: LoadedDigest) -> list[Change]:
    """Pair promotions that share an instruction example (the same operator preference even
    when a new wording joined it); the rest were added or removed."""
    unmatched = list(old.promotions)
    changes: list[Change] = []
    for p in new.promotions:
        twin = next((o for o in unmatched if set(o.examples) & set(p.examples)), None)
        if twin is None:
            changes.append(Change("promotions", "added", repr(p.examples[0]), after=_promotion(p)))
            continue
        unmatched.remove(twin)
        if twin != p:
            changes.append(
                Change(
                    "promotions",
                    "changed",
                    repr(p.examples[0]),
                    before=_promotion(twin),
                    after=_promotion(p),
                )
            )
    removed = [
        Change("promotions", "removed", repr(o.examples[0]), before=_promotion(o))
        for o in unmatched
    ]
    return removed + changes


def _keyed(d: LoadedDigest) -> dict[str, dict[str, dict[str, Any]]]:
    # Entities are known by obj_id, patterns by node and description.
    return {
        "entities": {
            str(e.get("obj_id")): {k: v for k, v in e.items() if k != "obj_id"}
            for e in d.top_entities
        },
        "patterns": {
            f"node {p.get('node_id')}: {p.get('description')}": {"confidence": p.get("confidence")}
            for p in d.top_patterns
        },
        "global_stats": {"global_stats": dict(d.global_stats)} if d.global_stats else {},
    }


def diff_loaded(old: LoadedDigest, new: LoadedDigest) -> DigestDiff:
    """The differences between two loaded digests (an unloaded one counts as empty)."""
    a, b = _keyed(old), _keyed(new)
    changes = _promotions(old, new)
    for section in ("entities", "patterns", "global_stats"):
        changes += _section(section, a[section], b[section])
    return DigestDiff(old.md5, new.md5, tuple(changes))


def _load(path: Path) -> LoadedDigest:
    d = load_digest(path)
    if not d.loaded:
        raise DigestError(f"{path}: cannot compare: {d.status} ({d.warning})")
    return d


def diff_files(old: Path, new: Path) -> DigestDiff:
    """`sasctl digest --diff OLD NEW`: both must be loadable digests."""
    return diff_loaded(_load(old), _load(new))
