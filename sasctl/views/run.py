"""Render `sasctl run`: a live status line per decision on stderr, a summary on stdout."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.status import Status

from sasctl.audit.record import Decision, Outcome
from sasctl.navigate.session import RunSummary
from sasctl.render import Format, json_text, out, print_rows

STAGE_WORDS = {
    "resolve": "resolving",
    "escalate": "asking the VLM",
    "validate": "validating",
    "navigate": "navigating",
    "confirm": "confirming arrival",
}


def decision_line(d: Decision) -> str:
    """One plain line saying what happened to an instruction."""
    head = f"[{d.seq}] {d.instruction!r}"
    if d.nav_outcome == Outcome.CLARIFICATION:
        return f"{head} -> refused: negated instruction, clarification requested (robot stays)"
    if d.nav_outcome == Outcome.NOT_EXECUTED:
        return f"{head} -> escalated: {d.escalation_reason} (robot stays)"
    if d.nav_outcome == Outcome.VLM_FAILED:
        vr = d.vlm_response or {}
        why = vr.get("raw_reason") or vr.get("raw_reply") or ""
        return f"{head} -> L3b failed ({vr.get('parse_status')}): {why[:80]!r} (robot stays)"
    if d.nav_outcome == Outcome.BLOCKED:
        reason = d.validation.reason if d.validation else "blocked"
        return f"{head} -> node {d.node_id} {reason} (robot stays)"
    step = f" step {d.resolution_step}" if d.resolution_step is not None else ""
    err = f", {d.xy_error_m:.2f} m from goal" if d.xy_error_m is not None else ""
    conf = ""
    if d.confirmation:
        c = d.confirmation
        state = {True: "confirmed", False: "NOT confirmed", None: "unconfirmed"}[c.get("confirmed")]
        conf = f", {c.get('confirmation_method')} {state}"
    return (
        f"{head} -> {d.node_name} (node {d.node_id}) by {d.resolution_method}{step}: "
        f"{d.nav_outcome} in {d.timing.get('nav_total_s', 0.0):.1f} s{err}{conf}"
    )


class RunStatus:
    """The live status line: a spinner while a decision runs, one line when it is logged."""

    def __init__(self, console: Console | None = None, quiet: bool = False) -> None:
        self.console = console or Console(stderr=True, highlight=False)
        self.quiet = quiet
        self._status: Status | None = None

    def stage(self, instruction: str, stage: str) -> None:
        """Show what the current decision is doing (terminal only)."""
        if self.quiet or not self.console.is_terminal:
            return
        text = f"{escape(instruction)} · {STAGE_WORDS.get(stage, stage)}…"
        if self._status is None:
            self._status = self.console.status(text)
            self._status.start()
        else:
            self._status.update(text)

    def decided(self, decision: Decision) -> None:
        """Replace the spinner with the decision's line."""
        self.stop()
        if not self.quiet:
            self.console.print(escape(decision_line(decision)), soft_wrap=True)

    def note(self, text: str) -> None:
        """A warning or notice on stderr."""
        self.stop()
        self.console.print(escape(f"sasctl: {text}"), soft_wrap=True)

    def stop(self) -> None:
        """Remove the spinner."""
        if self._status is not None:
            self._status.stop()
            self._status = None


def show_run_summary(summary: RunSummary, fmt: Format) -> None:
    """Where the log is and what the run did."""
    if fmt is Format.json:
        out(json_text(summary.as_dict()))
        return
    rows: list[dict[str, Any]] = [
        {"item": "log", "value": str(summary.log_path)},
        {"item": "platform", "value": f"{summary.platform_id} ({summary.backend})"},
        {"item": "memory", "value": summary.memory_status},
        {"item": "decisions", "value": summary.decisions},
        *(
            {"item": f"nav_outcome {k}", "value": v}
            for k, v in summary.outcomes.items()
        ),
        *(
            {"item": f"method {k}", "value": v}
            for k, v in summary.methods.items()
        ),
        {"item": "stopped", "value": summary.stop_reason},
    ]  # fmt: skip
    print_rows(rows, ["item", "value"], fmt, title="sasctl run")
