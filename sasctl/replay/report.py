"""What a replay produced: per-decision verdicts and per-session tallies (see `replay`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, slots=True)
class Answer:
    """A method and node, as logged or as replayed (step and reason only when replayed)."""

    method: str
    node_id: int | None
    node_name: str | None = None
    step: int | None = None
    reason: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON form; the replay-only fields are omitted for logged answers."""
        d: dict[str, Any] = {"method": self.method, "node_id": self.node_id}
        d["node_name"] = self.node_name
        if self.reason is not None:
            d["step"] = self.step
            d["reason"] = self.reason
        return d


@dataclass(frozen=True, slots=True)
class ReplayEntry:
    """One logged decision and its replay."""

    file: str
    line: int
    session: str
    instruction: str
    logged: Answer
    replayed: Answer
    verdict: str  # agree | disagree | not_reproducible
    evidence: dict[str, Any] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @property
    def where(self) -> str:
        """file:line of the logged decision."""
        return f"{self.file}:{self.line}"

    def as_dict(self) -> dict[str, Any]:
        """JSON form of a disagreement."""
        return {
            "file": self.file,
            "line": self.line,
            "session": self.session,
            "instruction": self.instruction,
            "logged": self.logged.as_dict(),
            "replayed": self.replayed.as_dict(),
            "verdict": self.verdict,
            "evidence": self.evidence,
            "notes": list(self.notes),
        }


@dataclass(frozen=True, slots=True)
class SessionTally:
    """Agreement counts for one session group."""

    total: int
    agree: int
    disagree: int
    not_reproducible: int

    def as_dict(self) -> dict[str, int]:
        """JSON form."""
        return {
            "total": self.total,
            "agree": self.agree,
            "disagree": self.disagree,
            "not_reproducible": self.not_reproducible,
        }


@dataclass(frozen=True)
class ReplayReport:
    """Every replayed decision, the digests used, and the reader's issues."""

    entries: tuple[ReplayEntry, ...]
    digests: dict[str, str]
    issues: tuple[str, ...] = ()

    @property
    def total(self) -> int:
        """Decisions replayed."""
        return len(self.entries)

    @property
    def agree(self) -> int:
        """Decisions whose replay agrees with the log."""
        return sum(e.verdict == "agree" for e in self.entries)

    @property
    def not_reproducible(self) -> int:
        """Disagreements explained by an input the log does not carry."""
        return sum(e.verdict == "not_reproducible" for e in self.entries)

    @property
    def failures(self) -> int:
        """Reproducible decisions that do not agree: each one is a resolver bug or a log defect."""
        return sum(e.verdict == "disagree" for e in self.entries)

    def by_session(self) -> dict[str, SessionTally]:
        """Tallies per session group, sorted by name."""
        out: dict[str, SessionTally] = {}
        for s in sorted({e.session for e in self.entries}):
            es = [e for e in self.entries if e.session == s]
            out[s] = SessionTally(
                len(es),
                sum(e.verdict == "agree" for e in es),
                sum(e.verdict == "disagree" for e in es),
                sum(e.verdict == "not_reproducible" for e in es),
            )
        return out

    def as_dict(self) -> dict[str, Any]:
        """The `--format json` document: totals, every non-agreeing record, per-session tallies."""
        reproducible = self.total - self.not_reproducible
        return {
            "total": self.total,
            "agree": self.agree,
            "reproducible": reproducible,
            "agree_reproducible": self.agree,
            "not_reproducible": self.not_reproducible,
            "disagree": [e.as_dict() for e in self.entries if e.verdict != "agree"],
            "by_session": {k: v.as_dict() for k, v in self.by_session().items()},
            "notes": [
                {"file": e.file, "line": e.line, "note": n}
                for e in self.entries
                if e.verdict == "agree"
                for n in e.notes
            ],
            "digests": dict(sorted(self.digests.items())),
            "issues": list(self.issues),
        }
