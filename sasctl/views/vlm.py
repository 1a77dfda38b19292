"""Render `sasctl vlm` results: the exact prompt, or an endpoint check."""

from __future__ import annotations

from typing import Any

from sasctl.navigate.inspect import ShownPrompt
from sasctl.render import Format, json_text, out, print_rows, warn


def show_prompt(shown: ShownPrompt, fmt: Format) -> None:
    """The prompt verbatim on stdout (table), or with its hash and section map (json)."""
    if shown.warning:
        warn(shown.warning)
    if fmt is Format.json:
        out(
            json_text(
                {
                    "kind": shown.kind,
                    "prompt": shown.text,
                    "prompt_sha256": shown.sha256,
                    "chars": len(shown.text),
                    "sections": [{"section": s, "line": n} for s, n in shown.sections],
                }
            )
        )
        return
    out(shown.text)


def show_check(result: dict[str, Any], fmt: Format) -> None:
    """What the endpoint reported."""
    if fmt is Format.json:
        out(json_text(result))
        return
    print_rows([{"field": k, "value": v} for k, v in result.items()], ["field", "value"], fmt)
