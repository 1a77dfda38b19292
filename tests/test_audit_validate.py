"""`sasctl validate`: the dataset validates, every broken fixture is reported at its line."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import orjson
import pytest

from sasctl.audit import read_lines
from sasctl.audit.schema import violations
from sasctl.audit.validate import validate_file, validate_paths
from tests.conftest import DATASET, FIXTURES, run_cli

BROKEN = FIXTURES / "logs" / "broken"
EXPECTED: dict[str, dict[str, object]] = json.loads((BROKEN / "EXPECTED.json").read_text())
AUDITS = sorted(DATASET.glob("session_*/audits/*.jsonl"))


def test_dataset_validates_with_the_funnel_counts() -> None:
    report = validate_paths([DATASET])
    assert report.valid, [str(e) for f in report.files for e in f.errors][:5]
    # Sessions A-C (17 logs, 165 decisions) and the 115 real schema-2.1 logs of session E.
    assert len(report.files) == 17 + 115
    assert report.records == {"session_start": 132, "navigator_startup": 132, "decision": 286}
    by_session: dict[str, int] = {}
    for f in report.files:
        session = next(p for p in Path(f.file).parts if p.startswith("session_"))
        by_session[session] = by_session.get(session, 0) + f.records["decision"]
    assert by_session == {"session_a": 85, "session_b": 76, "session_c": 4, "session_e": 121}
    assert all(not f.warnings for f in report.files)


def test_memory_files_are_not_taken_for_audit_logs() -> None:
    files = {Path(f.file).name for f in validate_paths([DATASET]).files}
    assert not any(name.startswith("M") for name in files)


def test_the_broken_corpus_is_large_enough() -> None:
    assert len(EXPECTED) >= 20


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_each_broken_file_is_reported_at_its_line(name: str) -> None:
    want = EXPECTED[name]
    report = validate_file(BROKEN / name)
    found = report.errors if want["error"] else report.warnings
    assert report.valid is (not want["error"])
    assert len(found) >= 1
    first = found[0]
    assert first.line == want["line"], [str(x) for x in found]
    if "pointer" in want:
        assert {e.line for e in report.errors} == {want["line"]}
        assert any(getattr(e, "pointer", None) == want["pointer"] for e in found), [
            str(x) for x in found
        ]
    else:
        assert first.kind == want["kind"]
        # one defect each: nothing else is wrong with the file
        assert len(report.errors) + len(report.warnings) == 1


def test_cli_exit_codes_and_json_shape() -> None:
    ok = run_cli("validate", str(DATASET), "--format", "json")
    assert ok.returncode == 0, ok.stderr
    doc = json.loads(ok.stdout)
    assert set(doc) == {"valid", "files", "records", "errors", "warnings"}
    assert doc["valid"] is True and doc["records"]["decision"] == 165 + 121

    bad = run_cli("validate", str(BROKEN), "--format", "json")
    assert bad.returncode == 1
    doc = json.loads(bad.stdout)
    assert doc["valid"] is False
    assert {"file", "line", "pointer", "message"} <= set(doc["errors"][0])
    files_with_errors = {Path(e["file"]).name for e in doc["errors"]}
    assert files_with_errors == {n for n, w in EXPECTED.items() if w["error"]}

    empty = run_cli("validate", str(FIXTURES / "env"))
    assert empty.returncode == 2 and "no audit logs found" in empty.stderr

    missing = run_cli("validate", "no/such/dir")
    assert missing.returncode == 2
    assert "no/such/dir" in missing.stderr and "Traceback" not in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1


def test_human_output_names_file_line_and_pointer() -> None:
    res = run_cli("validate", str(BROKEN / "s10_negative_resolve_ms.jsonl"))
    assert res.returncode == 1
    # the table and summary on stdout, each error on stderr
    assert "s10_negative_resolve_ms.jsonl:5: /timing/resolve_ms:" in res.stderr
    assert "INVALID (1 errors, 0 warnings)" in res.stdout


def test_validation_never_modifies_its_input(tmp_path: Path) -> None:
    src = BROKEN / "r07_truncated_last_line.jsonl"
    before = src.read_bytes()
    validate_paths([src])
    assert src.read_bytes() == before


def test_schema_2_1_log_validates() -> None:
    report = validate_paths([FIXTURES / "logs" / "v2_1"])
    assert report.valid, [str(e) for f in report.files for e in f.errors]
    assert report.records["shutdown"] == 1


def _mutations(rec: dict[str, object]) -> list[dict[str, object]]:
    out = []
    for key, bad in [
        ("node_id", "7"),
        ("timestamp", -1),
        ("platform_id", ""),
        ("resolution_method", "x"),
        ("_seq", 1.5),
        ("nav_outcome", 3),
    ]:
        m = copy.deepcopy(rec)
        m[key] = bad
        out.append(m)
    return out


def test_compiled_and_reference_validators_agree() -> None:
    """The fast path (fastjsonschema) and jsonschema 2020-12 must say the same valid/invalid."""
    import jsonschema

    from sasctl.audit.schema import audit_schema

    ref = jsonschema.Draft202012Validator(audit_schema())
    records = [r.data for f in AUDITS for r in read_lines(f) if not hasattr(r, "kind")]
    assert len(records) == 199
    decisions = [r for r in records if r["_type"] == "decision"][:20]
    for rec in records + [m for d in decisions for m in _mutations(d)]:
        assert (violations(rec) == []) == ref.is_valid(rec), orjson.dumps(rec)[:200]
