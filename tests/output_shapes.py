"""The JSON documents sasctl prints and writes, and the JSON Schemas under schemas/ for them.

`samples()` runs every command with `--format json` (in-process, on the public dataset and on
small inputs that reach the other branches) and reads the published file formats (digest,
M1–M5 records, policy.yaml). `infer()` turns samples into a JSON Schema (Draft 2020-12): types,
the keys present in every sample as `required`, item shapes; objects keyed by data (sessions,
record types, MD5s) are declared in MAPS and become `additionalProperties`. `python -m
tests.output_shapes` rewrites schemas/*.json from the samples (review the diff, as for golden
files); tests/test_output_schemas.py checks that what the commands print today fits them, and
that the committed schemas are exactly what this module writes (a hand edit, or an output that
changed without its schema, fails there). A shape only some inputs reach (a null, a key present
only sometimes) needs a sample that reaches it, here, not an edit of the schema.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any
from unittest import mock

import orjson
import yaml

from tests.conftest import DATASET, FIXTURES, MEMORY, ROOT, run_cli
from tests.stats_helpers import decision, write_log

SCHEMAS = ROOT / "schemas"
DRAFT = "https://json-schema.org/draft/2020-12/schema"
DIGEST_B = MEMORY / "memory_digest_97241265.json"
DIGEST_A = MEMORY / "memory_digest_a18b610f.json"

# name -> (title, JSON pointer-like paths of objects keyed by data; `*` = every array item).
SHAPES: dict[str, tuple[str, frozenset[str]]] = {
    "validate": ("sasctl validate --format json", frozenset({"/records", "/files/*/records"})),
    "env_show": ("sasctl env show --format json", frozenset({"/pois_by_class"})),
    "env_check": ("sasctl env check --format json", frozenset()),
    "vlm_prompt": ("sasctl vlm prompt --format json", frozenset()),
    "vlm_check": ("sasctl vlm check --format json", frozenset()),
    "resolve": ("sasctl resolve --format json: one object per line (JSON Lines)", frozenset()),
    "replay": ("sasctl replay --format json", frozenset({"/by_session", "/digests"})),
    "monitor": ("sasctl monitor --format json: one event per line (JSON Lines)",
                frozenset({"/platforms/*/outcomes", "/platforms/*/scenarios"})),
    "run": ("sasctl run --format json (the summary)",
            frozenset({"/nav_outcomes", "/resolution_methods"})),
    "extract": ("sasctl extract --format json", frozenset({"/counts"})),
    "digest": ("sasctl digest --format json", frozenset()),
    "digest_diff": ("sasctl digest --diff --format json", frozenset({"/summary"})),
    "refresh": ("sasctl refresh --format json",
                frozenset({"/diff/summary", "/ledger_entry/changes"})),
    "config_show": ("sasctl config show --format json",
                    frozenset({"/values", "/platforms", "/platforms/*"})),
    "stats_funnel": ("sasctl stats funnel --format json (one column per session)",
                     frozenset({"/*"})),
    "stats_learning": ("sasctl stats learning --format json", frozenset()),
    "stats_transfer": ("sasctl stats transfer --format json", frozenset()),
    "stats_concurrent": ("sasctl stats concurrent --format json", frozenset()),
    "stats_latency": ("sasctl stats latency --format json", frozenset()),
    "stats_fastpath": ("sasctl stats fastpath --format json", frozenset()),
    "stats_tests": ("sasctl stats tests --format json", frozenset()),
    "stats_discrepancies": ("sasctl stats discrepancies --format json", frozenset()),
    "stats_sensitivity": ("sasctl stats sensitivity --format json", frozenset({"/digests"})),
    "stats_rates": ("sasctl stats rates --format json", frozenset()),
    "export": ("sasctl export --format json", frozenset({"/rows"})),
    "memory_digest": ("memory_digest.json, the compiled digest (§5.4)", frozenset()),
    "memory_m1": ("M1_environment.jsonl: one record per line",
                  frozenset({"/position_distribution", "/success_rate_by_platform",
                             "/visit_count_by_platform"})),
    "memory_m2": ("M2_temporal_patterns.jsonl: one record per line", frozenset()),
    "memory_m3": ("M3_operator_preferences.jsonl: one record per line",
                  frozenset({"/method_distribution"})),
    "memory_m4": ("M4_*.jsonl: one record per line",
                  frozenset({"/category_distribution", "/signature_distribution"})),
    "memory_m5": ("M5_task_history.jsonl: one record per line", frozenset()),
    "policy": ("policy.yaml (as YAML data)", frozenset({"/tunables"})),
}  # fmt: skip
# Keys of a map-like object that are nonetheless always there (funnel rows: label, row_type,
# total beside one column per session).
FIXED_KEYS: dict[str, dict[str, tuple[str, ...]]] = {
    "stats_funnel": {"/*": ("label", "row_type", "total")},
}


def _one_poi_map(where: Path) -> Path:
    """fixtures/env/tiny with only its bench: a map whose semantic targets all share one node."""
    tiny = FIXTURES / "env" / "tiny"
    where.mkdir()
    for name in ("policy.yaml", "route_graph.geojson"):
        (where / name).write_bytes((tiny / name).read_bytes())
    pois = json.loads((tiny / "semantic_objects_static.geojson").read_bytes())
    pois["features"] = [f for f in pois["features"] if f["properties"]["obj_id"] == "bench_hall"]
    (where / "semantic_objects_static.geojson").write_text(json.dumps(pois), encoding="utf-8")
    return where


def _json(*args: str, stdin: str | None = None) -> Any:
    r = run_cli(*args, "--format", "json", stdin=stdin)
    assert r.returncode in (0, 1), (args, r.stderr)
    return json.loads(r.stdout)


def _lines(path: Path) -> Iterator[Any]:
    for raw in path.read_bytes().splitlines():
        if raw.strip():
            yield orjson.loads(raw)


def samples() -> dict[str, list[Any]]:
    """Every shape's sample documents (one list of documents per schema name)."""
    from sasctl.vlm.fake_ollama import FakeOllama
    from sasctl.vlm.script import Script

    out: dict[str, list[Any]] = {name: [] for name in SHAPES}
    data = str(DATASET)
    with tempfile.TemporaryDirectory() as tmp_:
        tmp = Path(tmp_)
        add: Callable[[str, Any], None] = lambda name, doc: out[name].append(doc)  # noqa: E731
        add("validate", _json("validate", data))
        add("validate", _json("validate", str(FIXTURES / "logs" / "broken")))
        add("env_show", _json("env", "show"))
        add("env_check", _json("env", "check", "--env", str(FIXTURES / "env" / "tiny")))
        bare = tmp / "bare"  # a directory holding nothing but a Nav2 graph: notes, default site
        bare.mkdir()
        (bare / "sample_graph.geojson").write_bytes(
            (FIXTURES / "nav2" / "graphs" / "sample_graph.geojson").read_bytes()
        )
        add("env_show", _json("env", "show", "--env", str(bare)))
        add("env_check", _json("env", "check", "--env", str(bare)))
        add("vlm_prompt", _json("vlm", "prompt", "go somewhere", "--digest", str(DIGEST_B)))
        add("vlm_prompt", _json("vlm", "prompt", "--confirm", "9"))
        with FakeOllama(Script.from_items([{"kind": "decision", "reply": "{}"}])) as fake:
            add("vlm_check", _json("vlm", "check", fake.spec()))
        text = "go to cb204\nnever go to the toilet\nTake me somewhere pretty\nnode 99\n"
        r = run_cli("resolve", "--file", "-", "--digest", str(DIGEST_B), "-f", "json", stdin=text)
        out["resolve"] += [json.loads(line) for line in r.stdout.splitlines()]
        r = run_cli("resolve", "go to a place to take a short break for personal needs",
                    "--digest", str(DIGEST_B), "--explain", "-f", "json")  # fmt: skip
        out["resolve"] += [json.loads(line) for line in r.stdout.splitlines()]
        # ... and an answer after a rewrite (a bare room number spelled as the room).
        needs = "I need a seat\nit's cold in here\ntake me to the cafeteria\ntake me to lab 202\n"
        r = run_cli("resolve", "--pose", "4.5,1.65", "--cascade", "semantic", "--explain",
                    "-f", "json", stdin=needs)  # fmt: skip
        out["resolve"] += [json.loads(line) for line in r.stdout.splitlines()]
        one = _one_poi_map(tmp / "one")  # every target holds the one node: no runner-up (null)
        r = run_cli("resolve", "I want to rest", "--env", str(one), "--cascade", "semantic",
                    "--pose", "0,0", "--explain", "-f", "json")  # fmt: skip
        out["resolve"] += [json.loads(line) for line in r.stdout.splitlines()]
        add("replay", _json("replay", data, "--digest-dir", str(MEMORY)))
        add("replay", _json("replay", data, "--digest-dir", str(MEMORY), "--cascade", "semantic"))
        # ... and a platform without a VLM call (its VLM medians are null).
        for logs in (data, str(FIXTURES / "logs" / "v2_2")):
            r = run_cli("monitor", logs, "--once", "--format", "json")
            out["monitor"] += [json.loads(line) for line in r.stdout.splitlines()]
        # A semantic-step answer, which replay (Algorithm 1) reports as not reproducible.
        run_cli("run", "--platform", "xplorer-c", "--logs", str(tmp / "sem"), "--seed", "3", "-q",
                "--cascade", "semantic", stdin="go to cb204\nI need a seat\n")  # fmt: skip
        add("replay", _json("replay", str(tmp / "sem"), "--digest-dir", str(MEMORY)))
        # A logged answer today's map cannot give: replay escalates (no step) and disagrees.
        lost = decision("go to the cafeteria", "L3a_deterministic", 5)
        lost["extra"]["resolution_step"] = 2
        write_log(tmp / "lost" / "s" / "audit.jsonl", "xplorer-c", [lost], schema="2.1")
        add("replay", _json("replay", str(tmp / "lost"), "--digest-dir", str(MEMORY)))
        add("run", _json("run", "--platform", "xplorer-b", "--logs", str(tmp / "logs"),
                         "--digest", str(DIGEST_B), stdin=text))  # fmt: skip
        add("extract", _json("extract", data, "--memory", str(tmp / "m"),
                             "--platforms", "xplorer-b,xplorer-c"))  # fmt: skip
        add("digest", _json("digest", "--memory", str(tmp / "m")))
        add("digest_diff", _json("digest", "--diff", str(DIGEST_A), str(DIGEST_B)))
        add("digest_diff", _json("digest", "--diff", str(DIGEST_B), str(DIGEST_B)))
        add("refresh", _json("refresh", str(DATASET / "session_a"), "--memory", str(tmp / "r")))
        add("refresh", _json("refresh", data, "--memory", str(tmp / "r")))
        add("config_show", _json("config", "show"))
        with mock.patch.dict("os.environ", {"SASCTL_VLM_OPTIONS": "temperature=0,seed=7"}):
            add("config_show", _json("config", "show"))  # a list value
        add("export", _json("export", data, "--out", str(tmp / "ds")))
        add("export", _json("export", data, "--out", str(tmp / "ds")))  # again: all unchanged
        for cmd in ("funnel", "learning", "transfer", "concurrent", "latency", "fastpath",
                    "tests", "discrepancies", "rates"):  # fmt: skip
            add(f"stats_{cmd}", _json("stats", cmd, data))
        add("stats_sensitivity", _json("stats", "sensitivity", data, "--digest-dir", str(MEMORY)))
        add("memory_digest", orjson.loads(DIGEST_B.read_bytes()))
        add("memory_digest", orjson.loads(DIGEST_A.read_bytes()))
        add("memory_digest", orjson.loads((tmp / "m" / "memory_digest.json").read_bytes()))
        for mem in (MEMORY, tmp / "m"):
            for name, pattern in (("memory_m1", "M1_*.jsonl"), ("memory_m2", "M2_*.jsonl"),
                                  ("memory_m3", "M3_*.jsonl"), ("memory_m4", "M4_*.jsonl"),
                                  ("memory_m5", "M5_*.jsonl")):  # fmt: skip
                for f in sorted(mem.glob(pattern)):
                    out[name] += list(_lines(f))
        for policy in (ROOT / "sasctl" / "env" / "data" / "fiir" / "policy.yaml",
                       *sorted((FIXTURES / "env").glob("*/policy.yaml"))):  # fmt: skip
            add("policy", yaml.safe_load(policy.read_text()))
    return out


def _type(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, int):
        return "integer"
    if isinstance(v, float):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "array"
    return "object"


def infer(values: list[Any], maps: frozenset[str], fixed: dict[str, tuple[str, ...]],
          path: str = "") -> dict[str, Any]:  # fmt: skip
    """A schema every value fits: types, required keys, item and property shapes."""
    types = {_type(v) for v in values}
    if {"integer", "number"} <= types:
        types.discard("integer")
    schema: dict[str, Any] = {}
    if types == {"null"}:
        return {"description": "null in every sample"}
    schema["type"] = sorted(types)[0] if len(types) == 1 else sorted(types)
    objects = [v for v in values if isinstance(v, dict)]
    if objects:
        if path in maps:
            inner = [x for o in objects for k, x in o.items() if k not in fixed.get(path, ())]
            keep = fixed.get(path, ())
            if keep:
                schema["required"] = list(keep)
                schema["properties"] = {
                    k: infer([o[k] for o in objects if k in o], maps, fixed, f"{path}/{k}")
                    for k in keep
                }
            if inner:
                schema["additionalProperties"] = infer(inner, maps, fixed, f"{path}/*")
        else:
            keys = sorted({k for o in objects for k in o})
            schema["properties"] = {
                k: infer([o[k] for o in objects if k in o], maps, fixed, f"{path}/{k}")
                for k in keys
            }
            schema["required"] = [k for k in keys if all(k in o for o in objects)]
    arrays = [v for v in values if isinstance(v, list)]
    items = [x for a in arrays for x in a]
    if items:
        schema["items"] = infer(items, maps, fixed, f"{path}/*")
    return schema


def schema_of(name: str, docs: list[Any]) -> dict[str, Any]:
    """The published schema of one shape."""
    title, maps = SHAPES[name]
    body = infer(docs, maps, FIXED_KEYS.get(name, {}))
    return {"$schema": DRAFT, "$id": f"schemas/{name}.json", "title": title, **body}


def schema_text(name: str, docs: list[Any]) -> str:
    """schemas/NAME.json as `write_all` writes it."""
    assert docs, name
    return json.dumps(schema_of(name, docs), indent=2, sort_keys=False) + "\n"


def write_all() -> None:
    """Regenerate schemas/*.json from today's outputs (not checked against the old ones)."""
    from unittest import mock

    with mock.patch("tests.conftest.check_json_output"):
        found = samples()
    for name, docs in found.items():
        (SCHEMAS / f"{name}.json").write_text(schema_text(name, docs))


if __name__ == "__main__":
    write_all()
