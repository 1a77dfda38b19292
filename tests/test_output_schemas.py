"""schemas/: each command's `--format json` output and the published file formats.

Every in-process CLI run of the tests checks its JSON output against its schema
(conftest.check_json_output); here the schemas themselves, the file formats and the commands no
other test asks for JSON.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import orjson
import pytest
import yaml
from jsonschema import Draft202012Validator

from tests.conftest import FIXTURES, MEMORY, ROOT, Ran, check_json_output, output_schema, run_cli
from tests.output_shapes import SHAPES, samples, schema_text

SCHEMAS = ROOT / "schemas"


def schema(name: str) -> Draft202012Validator:
    return Draft202012Validator(json.loads((SCHEMAS / f"{name}.json").read_text()))


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_every_schema_is_a_valid_draft_2020_12_schema(name: str) -> None:
    doc = json.loads((SCHEMAS / f"{name}.json").read_text())
    Draft202012Validator.check_schema(doc)
    assert doc["$id"] == f"schemas/{name}.json" and doc["title"]


def test_the_schemas_are_what_output_shapes_generates() -> None:
    """schemas/ is generated (`python -m tests.output_shapes`), never edited: a schema that is
    not what the samples of today's outputs give has drifted from the outputs."""
    found = samples()  # (every sample is also checked against the committed schema: run_cli)
    drifted = [
        name
        for name, docs in sorted(found.items())
        if schema_text(name, docs) != (SCHEMAS / f"{name}.json").read_text()
    ]
    assert not drifted, (
        f"schemas/ differs from the outputs for {', '.join(drifted)}: run "
        "`python -m tests.output_shapes` and review the diff (add a sample to reach a shape)"
    )


def test_every_json_command_has_a_schema() -> None:
    import typer

    from sasctl.cli import app

    def walk(cmd: Any, prefix: tuple[str, ...]) -> list[tuple[str, ...]]:
        found = []
        for name, sub in getattr(cmd, "commands", {}).items():
            found += walk(sub, (*prefix, name))
        if any("--format" in p.opts for p in getattr(cmd, "params", [])):
            found.append(prefix)
        return found

    commands = walk(typer.main.get_command(app), ())
    assert len(commands) > 20
    for words in commands:
        name = output_schema((*words, "--format", "json"))
        assert name is not None and (SCHEMAS / f"{name}.json").exists(), words


def _records(path: Path) -> list[Any]:
    return [orjson.loads(line) for line in path.read_bytes().splitlines() if line.strip()]


@pytest.mark.parametrize(
    ("name", "pattern"),
    [("memory_m1", "M1_*.jsonl"), ("memory_m2", "M2_*.jsonl"), ("memory_m3", "M3_*.jsonl"),
     ("memory_m4", "M4_*.jsonl"), ("memory_m5", "M5_*.jsonl")],
)  # fmt: skip
def test_published_memory_records_fit(name: str, pattern: str) -> None:
    v = schema(name)
    files = sorted(MEMORY.glob(pattern))
    assert files
    for f in files:
        for rec in _records(f):
            assert not list(v.iter_errors(rec)), (f, rec)


def test_published_digests_and_policies_fit() -> None:
    v = schema("memory_digest")
    for f in sorted(MEMORY.glob("memory_digest_*.json")):
        assert not list(v.iter_errors(orjson.loads(f.read_bytes()))), f
    p = schema("policy")
    for f in [
        ROOT / "sasctl/env/data/fiir/policy.yaml",
        *sorted(FIXTURES.glob("env/*/policy.yaml")),
    ]:
        assert not list(p.iter_errors(yaml.safe_load(f.read_text()))), f


def test_a_changed_shape_fails_the_check() -> None:
    good = run_cli("env", "check", "--env", str(FIXTURES / "env" / "tiny"), "--format", "json")
    assert good.returncode == 0
    doc = json.loads(good.stdout)
    doc["nodes"] = "three"
    bad = Ran(0, json.dumps(doc), "")
    with pytest.raises(AssertionError, match=r"env_check\.json"):
        check_json_output(("env", "check", "--format", "json"), bad)
    del doc["nodes"]
    with pytest.raises(AssertionError, match="'nodes' is a required property"):
        check_json_output(("env", "check", "--format", "json"), Ran(0, json.dumps(doc), ""))


@pytest.mark.parametrize(
    "args",
    [
        ("config", "show"),
        ("env", "show"),
        ("env", "check"),
        ("vlm", "prompt", "--confirm", "9"),
        ("resolve", "go to cb204"),
        ("digest", "--diff", str(MEMORY / "memory_digest_a18b610f.json"),
         str(MEMORY / "memory_digest_97241265.json")),
    ],
)  # fmt: skip
def test_cheap_commands_print_one_document_of_their_shape(args: tuple[str, ...]) -> None:
    r = run_cli(*args, "--format", "json")  # run_cli checks the schema
    assert r.returncode == 0, r.stderr
    if args[0] != "resolve":
        json.loads(r.stdout)  # exactly one document
