"""`sasctl resolve` as a user runs it (issue 3, item 5)."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import orjson

from sasctl.env.load import BUNDLED, json_twin, load_yaml
from sasctl.env.world import EMPTY_MD5
from tests.conftest import DATASET, MEMORY, run_cli
from tests.golden.gen_twins import TWINNED

DIGEST = str(MEMORY / "memory_digest_97241265.json")
KEYS = {"instruction", "node_id", "node_name", "method", "step", "reason", "resolve_ms", "match"}


def test_one_instruction_as_json_without_digest() -> None:
    p = run_cli("resolve", "go to lab_cb204", "--format", "json")
    assert p.returncode == 0, p.stderr
    (line,) = p.stdout.splitlines()
    rec = orjson.loads(line)
    assert set(rec) >= KEYS
    assert (rec["node_id"], rec["node_name"], rec["method"], rec["step"]) == (
        5,
        "cb204",
        "L3a_deterministic",
        2,
    )
    assert rec["match"] is None and rec["resolve_ms"] > 0
    assert "Step 0 (M3 preferences) is off" in p.stderr


def test_file_gives_jsonl_one_per_instruction(tmp_path: Path) -> None:
    src = tmp_path / "instructions.txt"
    src.write_text(
        "# operator script\n"
        "go to a place to take a short break for personal needs\n\n"
        "nu mă duce la toaletă\n"
        "Take me to the closest plant\n",
        encoding="utf-8",
    )
    before = src.read_bytes()
    p = run_cli(
        "resolve", "--file", str(src), "--digest", DIGEST, "--pose", "2.2,4.8", "-f", "json"
    )
    assert p.returncode == 0, p.stderr
    recs = [orjson.loads(x) for x in p.stdout.splitlines()]
    assert [(r["method"], r["node_id"], r["step"]) for r in recs] == [
        ("L3a_m3_preference", 0, 0),
        ("escalate", None, None),
        ("L3a_deterministic", 14, 6),
    ]
    assert recs[0]["match"]["preference_idx"] == 1
    assert (recs[1]["reason"], recs[1]["forbidden_nodes"]) == ("negation", [0, 4])
    assert p.stderr == ""
    assert src.read_bytes() == before


def test_explain_shows_each_step() -> None:
    p = run_cli("resolve", "go to cb203", "--explain")
    assert p.returncode == 0
    assert "escalate to L3b (ambiguous_step4: lab_cb203_entrance, lab_cb203_exit" in p.stdout
    assert "step4: lab_cb203_entrance=1, lab_cb203_exit=1" in p.stdout


def test_a_corrupt_digest_is_a_warning_not_a_crash(tmp_path: Path) -> None:
    bad = tmp_path / "digest.json"
    bad.write_text('{"l3a_promotions_ready": [')
    p = run_cli("resolve", "go to a place to take a short break for personal needs",
                "--digest", str(bad))  # fmt: skip
    assert p.returncode == 0
    assert "escalate to L3b" in p.stdout
    assert p.stderr.startswith("warning: ") and "not valid JSON" in p.stderr


def test_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    latin = tmp_path / "latin1.txt"
    latin.write_bytes("go to cb204\nnu m\xe3 duce\n".encode("latin-1"))
    for args, needle in [
        (("resolve", "go", "--pose", "1,x"), "--pose"),
        (("resolve", "go", "--threshold", "1.5"), "--threshold"),
        (("resolve",), "no instructions"),  # an empty pipe
        (("resolve", "go", "--replay", str(DATASET)), "No such option: --replay"),
        (("resolve", "go", "--file", str(latin)), "not both"),
        (("replay", str(DATASET)), "--digest-dir"),
        (("resolve", "--file", str(tmp_path / "none.txt")), "no such file"),
        (("resolve", "--file", str(latin)), f"{latin}:2: not UTF-8"),
    ]:
        p = run_cli(*args)
        assert p.returncode == 2, (args, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0]


def test_replay_json_and_table() -> None:
    p = run_cli("replay", str(DATASET), "--digest-dir", str(MEMORY), "-f", "json")
    assert p.returncode == 0, p.stderr
    doc = orjson.loads(p.stdout)
    assert {"total", "agree", "disagree", "by_session"} <= set(doc)
    # Sessions A-C and E; E's three unreproducible decisions ran on an unpublished digest.
    assert (doc["total"], doc["agree"], len(doc["disagree"])) == (286, 278, 8)
    p = run_cli("replay", str(DATASET), "--digest-dir", str(MEMORY), "-f", "md")
    assert "| session_b | 76 | 76 | 0 | 0 |" in p.stdout
    p = run_cli("replay", str(DATASET), "--digest-dir", str(MEMORY))
    assert "278/278 reproducible decisions agree" in p.stdout
    assert "session_a/audits/audit_20260422_133920.jsonl:9" in p.stdout


def test_env_option_uses_another_map(tmp_path: Path) -> None:
    # Session E's map renamed the fire hydrant to a fire extinguisher (corrected ontology).
    cfg = DATASET / "session_e" / "day1_20260820" / "config"
    env_dir = tmp_path / "env"
    env_dir.mkdir()
    (env_dir / "route_graph.geojson").write_bytes((cfg / "route_graph_fiir.geojson").read_bytes())
    (env_dir / "semantic_objects_static.geojson").write_bytes(
        (cfg / "semantic_objects_static_v2.geojson").read_bytes()
    )
    (env_dir / "policy.yaml").write_bytes((DATASET.parent / "config" / "policy.yaml").read_bytes())
    p = run_cli("resolve", "go to the fire extinguisher", "--env", str(env_dir), "-f", "json")
    rec = orjson.loads(p.stdout)
    assert (rec["node_id"], rec["step"]) == (8, 5)
    p = run_cli("resolve", "go to the fire extinguisher", "-f", "json")  # bundled A-C map
    assert orjson.loads(p.stdout)["method"] == "escalate"


# Not on the resolve path: the analytics stack, schema validation, YAML (the bundled map's
# policy and site come from their JSON twins) and rich (a resolve prints plain lines).
HEAVY = ("polars", "scipy", "matplotlib", "jsonschema", "numpy", "pyarrow", "statsmodels",
         "yaml", "rich", "onnxruntime", "msgspec")  # fmt: skip
# sasctl's own modules a resolve on the bundled map does not need: the decision record (the
# resolver shares only `audit.method` with it) and the typed decoder of fleet-sized maps.
OFF_PATH = ("sasctl.audit.record", "sasctl.env.typed")


def test_resolve_imports_no_heavy_library() -> None:
    # `sasctl resolve` must start fast: run the console script's entry point in-process (with
    # the one command it builds), then list modules.
    code = (
        "import sys\n"
        "from sasctl.cli import main\n"
        "try:\n"
        "    main(['resolve', 'go to cb204'])\n"
        "except SystemExit as e:\n"
        "    assert e.code == 0, e.code\n"
        "finally:\n"
        f"    print(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}"
        f" or m in {OFF_PATH!r}))\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.splitlines()[-1] == "[]"
    assert "node 5 cb204" in p.stdout


def test_a_digest_promotion_to_an_unknown_node_is_one_warning(tmp_path: Path) -> None:
    doc = orjson.loads(Path(DIGEST).read_bytes())
    doc["l3a_promotions_ready"][0]["node_id"] = 999
    bad = tmp_path / "d999.json"
    bad.write_bytes(orjson.dumps(doc))
    hot = "It is too hot in here, take me somewhere I can get some fresh air"
    p = run_cli("resolve", hot, "--digest", str(bad), "--format", "json")
    assert p.returncode == 0, p.stderr
    rec = orjson.loads(p.stdout)
    assert (rec["method"], rec["node_id"], rec["reason"]) == ("escalate", None, "no_match")
    assert p.stderr == (
        f"warning: {bad}: 1 promotion(s) ignored (preference_idx 0):"
        " node(s) 999 not in the route graph\n"
    )


def test_the_bundled_yaml_twins_hold_the_same_documents() -> None:
    # The default map reads policy.json / site.json instead of its YAML (no yaml at start-up).
    for name in TWINNED:
        yaml_path = BUNDLED / name
        twin = json_twin(yaml_path)
        assert twin is not None, f"{name} has no JSON twin"
        assert orjson.loads(twin.read_bytes()) == load_yaml(yaml_path, yaml_path.read_bytes()), (
            f"{twin} differs from {name}: regenerate it with `make golden`"
        )
    assert hashlib.md5(b"").hexdigest() == EMPTY_MD5
