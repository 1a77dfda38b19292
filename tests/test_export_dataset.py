"""`sasctl export`: a Hive-partitioned parquet dataset, appendable and idempotent per log, that
extract and stats read like the logs, and that DuckDB counts the same way sasctl does."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import duckdb
import pytest

from sasctl.audit import read_logs
from sasctl.audit.dataset import MARKER, export_logs
from sasctl.env import default_env
from sasctl.errors import UsageError
from sasctl.extract import ExtractOptions, run_extract
from sasctl.extract.read import read_memory
from tests.conftest import AC_LOGS, DATASET, FIXTURES, run_cli

SQL = FIXTURES / "sql" / "fleet_counts.sql"
ONE_LOG = sorted((DATASET / "session_b").rglob("audit_*.jsonl"))[0]


def _parts(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*.parquet"))}


def test_export_is_partitioned_idempotent_and_appendable(tmp_path: Path) -> None:
    out = tmp_path / "ds"
    first = export_logs([AC_LOGS], out)
    assert (first.logs, first.rows) == (17, {"decisions": 165, "startups": 17})
    assert (out / MARKER).is_file()
    parts = _parts(out)
    assert all(k.split("/")[1].startswith("platform_id=xplorer-") for k in parts)
    assert all(k.split("/")[2].startswith("date=2026-04-") for k in parts)
    again = export_logs([AC_LOGS], out)
    assert again.written == [] and len(again.unchanged) == len(parts) and _parts(out) == parts
    # A log that grew since: its own parts are rewritten, nothing is duplicated.
    grown = tmp_path / "logs" / ONE_LOG.name
    grown.parent.mkdir()
    lines = ONE_LOG.read_text().splitlines()
    grown.write_text("\n".join(lines[:-1]) + "\n")
    export_logs([grown], out)
    grown.write_text("\n".join(lines) + "\n")
    export_logs([grown], out)
    assert read_logs([out]).decisions.height == 165
    # A new log is appended.
    other = tmp_path / "logs2" / "audit_new.jsonl"
    other.parent.mkdir()
    other.write_text(ONE_LOG.read_text().replace(ONE_LOG.stem, "new"))
    n_new = read_logs([other]).decisions.height
    export_logs([other], out)
    assert read_logs([out]).decisions.height == 165 + n_new
    with pytest.raises(UsageError, match="not an export dataset"):
        export_logs([AC_LOGS], FIXTURES / "env")


def test_extract_and_stats_read_the_dataset_like_the_logs(tmp_path: Path) -> None:
    export_logs([AC_LOGS], tmp_path / "ds")
    logs, ds = read_logs([AC_LOGS]), read_logs([tmp_path / "ds"])
    assert ds.decisions.equals(logs.decisions) and ds.startups.equals(logs.startups)
    env = default_env()
    opts = ExtractOptions(env.policy.promotion, ("xplorer-b", "xplorer-c"))
    run_extract([AC_LOGS], tmp_path / "a", env, opts)
    run_extract([tmp_path / "ds"], tmp_path / "b", env, opts)
    for f in sorted((tmp_path / "a").iterdir()):
        assert f.read_bytes() == (tmp_path / "b" / f.name).read_bytes(), f.name
    funnel = run_cli("stats", "funnel", str(tmp_path / "ds"), "--format", "csv")
    assert funnel.returncode == 0
    published = FIXTURES / "dataset" / "docs" / "ac_inclusion_funnel.csv"
    assert funnel.stdout == published.read_bytes().decode()  # CRLF as published


def test_duckdb_counts_agree_with_sasctl_extract(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # the SQL names work/audit, as the README does
    export_logs([AC_LOGS], Path("work/audit"))
    run_extract([Path("work/audit")], Path("work/mem"), default_env(), ExtractOptions())
    mem = read_memory(Path("work/mem"))
    m5_sql, m3_sql = (
        dict(duckdb.sql(q).fetchall()) for q in SQL.read_text().split(";") if "SELECT" in q
    )
    assert (
        m5_sql
        == dict(Counter(mem.m5["platform_id"].to_list()))
        == {"xplorer-b": 78, "xplorer-c": 87}
    )
    m3: Counter[str] = Counter()
    for rec in mem.m3:
        m3.update(rec["method_distribution"])
    assert m3_sql == dict(m3) and sum(m3.values()) == sum(r["frequency"] for r in mem.m3)


def test_cli_export(tmp_path: Path) -> None:
    r = run_cli("export", AC_LOGS, "--out", str(tmp_path / "ds"))
    assert r.returncode == 0, r.stderr
    assert (
        "17 logs, 165 decisions, 17 startups -> 34 parquet parts written, 0 unchanged" in r.stdout
    )
    r = run_cli("export", str(tmp_path / "nope"), "--out", str(tmp_path / "ds"))
    assert r.returncode == 2 and "no such file or directory" in r.stderr
    assert json.loads((tmp_path / "ds" / MARKER).read_text())["version"] == 1
