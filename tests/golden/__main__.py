"""Regenerate every golden file: each `tests/golden/gen_*.py` has `generate(out_dir: Path)`."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import tests.golden

GOLDEN = Path(__file__).resolve().parents[2] / "fixtures" / "golden"


def main() -> None:
    """Run all generators into fixtures/golden/."""
    GOLDEN.mkdir(parents=True, exist_ok=True)
    for mod in sorted(m.name for m in pkgutil.iter_modules(tests.golden.__path__)):
        if mod.startswith("gen_"):
            print(f"golden: {mod}")
            importlib.import_module(f"tests.golden.{mod}").generate(GOLDEN)


if __name__ == "__main__":
    main()
