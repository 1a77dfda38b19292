"""The bundled map's JSON twins of its YAML files (read at start-up instead of the YAML).

They are derived, not golden outputs, but change the same way: on purpose, through
`make golden`, reviewed in the diff. `out_dir` is unused: the twins live beside the YAML.
"""

from __future__ import annotations

from pathlib import Path

import orjson

from sasctl.env.load import BUNDLED, load_yaml
from sasctl.fileio import write_atomic

TWINNED = ("policy.yaml", "site.yaml")


def generate(out_dir: Path) -> None:
    """Write policy.json and site.json from the bundled YAML."""
    for name in TWINNED:
        src = BUNDLED / name
        doc = load_yaml(src, src.read_bytes())
        data = orjson.dumps(doc, option=orjson.OPT_INDENT_2 | orjson.OPT_SORT_KEYS) + b"\n"
        write_atomic(src.with_suffix(".json"), data)
