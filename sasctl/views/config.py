"""Render `sasctl config show`: each configurable value, and where it came from."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sasctl.config import KEYS, Config
from sasctl.render import Format, json_text, out, print_rows

COLUMNS = ["key", "value", "source", "commands"]


def _plain(v: Any) -> Any:
    return str(v) if isinstance(v, Path) else v


def config_doc(c: Config) -> dict[str, Any]:
    """The `--format json` document (schemas/config_show.json)."""
    return {
        "files": [str(p) for p in c.files],
        "values": {k: {"value": _plain(c.get(k).value), "source": c.get(k).source} for k in KEYS},
        "platforms": {
            name: {k: {"value": v.value, "source": v.source} for k, v in prof.items()}
            for name, prof in sorted(c.profiles.items())
        },
    }


def show_config(c: Config, fmt: Format) -> None:
    """Effective values (flags override them all), their source, and the platform profiles."""
    if fmt is Format.json:
        out(json_text(config_doc(c)))
        return
    rows = [
        {
            "key": k,
            "value": _plain(c.get(k).value),
            "source": c.get(k).source,
            "commands": ", ".join(spec.commands) if len(spec.commands) < 4 else "most",
        }
        for k, spec in KEYS.items()
    ]
    for name, prof in sorted(c.profiles.items()):
        rows += [
            {"key": f"platforms.{name}.{k}", "value": v.value, "source": v.source,
             "commands": "run --platform " + name}
            for k, v in prof.items()
        ]  # fmt: skip
    files = ", ".join(str(p) for p in c.files) or "none found"
    print_rows(rows, COLUMNS, fmt, title=f"sasctl config (files: {files})")
