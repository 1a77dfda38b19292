"""Datasets out of core: `extract` and `stats` on an exported dataset give the bytes they give on
the logs, the dataset's M5 is a lazy plan written day by day, and bad datasets are one line."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import orjson
import polars as pl
import pytest

from sasctl.audit import scan_logs
from sasctl.audit.dataset import NULL_PARTITION, export_logs
from sasctl.env import default_env, load_env
from sasctl.extract import ExtractOptions, run_extract
from sasctl.extract.frame import USED
from sasctl.extract.lazy import LazyTasks
from sasctl.extract.run import _memory
from sasctl.extract.write import ROW_GROUP
from tests.conftest import AC_LOGS, DATASET, FIXTURES, run_cli
from tests.memory_logs import hand_logs

# The paper's sessions (schema 2.0) and a day of session E (2.1, another POI map), kept small:
# export reads log by log.
E_LOGS = sorted(str(p) for p in (DATASET / "session_e" / "day2_20260821").rglob("audit_*.jsonl"))
ALL_LOGS = [str(DATASET / s) for s in ("session_a", "session_b", "session_c")] + E_LOGS[:12]
SESSION_E_ENV = FIXTURES / "env" / "fiir_v2"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export") / "ds"
    export_logs(ALL_LOGS, out)
    return out


def _files(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


@pytest.mark.parametrize("fmt", ["jsonl", "parquet"])
@pytest.mark.parametrize("platforms", [None, "xplorer-b,xplorer-c"])
def test_extract_from_the_dataset_is_byte_identical_to_the_logs(
    dataset: Path, tmp_path: Path, fmt: str, platforms: str | None
) -> None:
    flags = ["--memory-format", fmt, "--env", str(SESSION_E_ENV), "--format", "json"]
    flags += ["--platforms", platforms] if platforms else []
    a = run_cli("extract", *ALL_LOGS, "--memory", str(tmp_path / "a"), *flags)
    b = run_cli("extract", str(dataset), "--memory", str(tmp_path / "b"), *flags)
    assert a.returncode == b.returncode == 0, (a.stderr, b.stderr)
    logs, ds = _files(tmp_path / "a"), _files(tmp_path / "b")
    assert sorted(logs) == sorted(ds) and len(logs) >= 6
    for name in logs:
        assert logs[name] == ds[name], name
    assert json.loads(a.stdout)["counts"] == json.loads(b.stdout)["counts"]
    assert json.loads(b.stdout)["counts"]["M5"] > 165


def test_the_dataset_m5_is_lazy_and_its_days_are_partitions(dataset: Path) -> None:
    scan = scan_logs([dataset], USED)
    assert scan.in_memory is None and isinstance(scan.decisions, pl.LazyFrame)
    memory = _memory(scan.decisions, scan.startups, default_env(), ExtractOptions())
    assert isinstance(memory.m5, LazyTasks)
    days = list(memory.m5.days())
    dates = sorted(p.name for p in dataset.glob("decisions/*/date=*"))
    assert len(days) == len({d.split("=")[1] for d in dates}) and len(days) > 1
    ts = [t for day in days for t in day["timestamp"].to_list()]
    n = scan.counts["decision"]
    assert ts == sorted(ts) and len(ts) == n and n > 165
    assert memory.tasks().total == n and memory.counts()["M5"] == n
    assert ROW_GROUP == 1 << 20  # pyarrow's default: what write_table would cut


def test_logs_and_a_dataset_together(dataset: Path, tmp_path: Path) -> None:
    part = tmp_path / "ac"
    export_logs([AC_LOGS], part)
    env = load_env(SESSION_E_ENV)
    run_extract([part, *E_LOGS[:12]], tmp_path / "mixed", env, ExtractOptions())
    run_extract(ALL_LOGS, tmp_path / "logs", env, ExtractOptions())
    assert _files(tmp_path / "mixed") == _files(tmp_path / "logs")


def _undated_log(tmp_path: Path) -> Path:
    """A session-B log whose second decision has no timestamp (it lands in the null partition)."""
    src = sorted((DATASET / "session_b").rglob("audit_*.jsonl"))[0]
    lines = src.read_text().splitlines()
    rec = json.loads(lines[3])
    del rec["timestamp"]
    lines[3] = json.dumps(rec)
    out = tmp_path / "logs" / src.name
    out.parent.mkdir()
    out.write_text("\n".join(lines) + "\n")
    return out


def test_a_decision_without_time_is_last_either_way(tmp_path: Path) -> None:
    log = _undated_log(tmp_path)
    export_logs([log], tmp_path / "ds")
    assert list((tmp_path / "ds").glob(f"decisions/*/date={NULL_PARTITION}/*.parquet"))
    run_extract([log], tmp_path / "a", default_env(), ExtractOptions())
    run_extract([tmp_path / "ds"], tmp_path / "b", default_env(), ExtractOptions())
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    m5 = (tmp_path / "b" / "M5_task_history.jsonl").read_text().splitlines()
    assert json.loads(m5[-1])["timestamp"] is None


STATS = ["funnel", "learning", "transfer", "concurrent", "latency", "fastpath", "tests",
         "discrepancies", "rates"]  # fmt: skip


@pytest.fixture(scope="module")
def ac_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export") / "ac"
    export_logs([AC_LOGS], out)
    return out


@pytest.mark.parametrize("command", STATS)
def test_stats_on_the_dataset_print_what_they_print_on_the_logs(
    ac_dataset: Path, command: str
) -> None:
    logs = run_cli("stats", command, AC_LOGS, "--format", "json")
    ds = run_cli("stats", command, str(ac_dataset), "--format", "json")
    assert logs.returncode == ds.returncode and logs.returncode in (0, 1), ds.stderr
    assert logs.stdout == ds.stdout and logs.stdout.strip()


def test_stats_report_on_the_dataset_writes_the_bytes_it_writes_on_the_logs(
    ac_dataset: Path, tmp_path: Path
) -> None:
    for name, src in (("logs", AC_LOGS), ("ds", str(ac_dataset))):
        r = run_cli("stats", "report", src, "--out", str(tmp_path / name), "--html", "--quiet")
        assert r.returncode in (0, 1), r.stderr
    for f in ("report.md", "report.html"):
        assert (tmp_path / "logs" / f).read_bytes() == (tmp_path / "ds" / f).read_bytes(), f
    figs = sorted((tmp_path / "logs" / "figures").iterdir())
    assert figs and all(f.read_bytes() == (tmp_path / "ds" / "figures" / f.name).read_bytes()
                        for f in figs)  # fmt: skip


def test_stats_on_a_dataset_scan_it_rather_than_load_it(ac_dataset: Path) -> None:
    from sasctl.stats.data import analyse

    a = analyse([ac_dataset])
    assert "Parquet SCAN" in a.decisions.explain()  # every query reads the parts
    logs = analyse([AC_LOGS])
    assert "Parquet" not in logs.decisions.explain()  # the logs' frame, classified once
    assert (a.height, a.sessions, len(a.files)) == (logs.height, logs.sessions, len(logs.files))


def test_a_part_holding_several_logs_counts_them_from_its_footer(
    ac_dataset: Path, tmp_path: Path
) -> None:
    from sasctl.audit.dataset import LOGS_KEY, log_keys

    ds = tmp_path / "ds"
    shutil.copytree(ac_dataset, ds)
    n = log_keys(ds).len()
    assert n == sum(1 for s in "abc" for _ in (DATASET / f"session_{s}").rglob("*.jsonl"))
    part = sorted(ds.glob("decisions/*/*/*.parquet"))[0]
    keys = [part.stem.removeprefix("part-"), "compacted-1", "compacted-2"]
    pl.read_parquet(part).write_parquet(part, metadata={LOGS_KEY: json.dumps(keys)})
    assert log_keys(ds).len() == n + 2
    r = run_cli("stats", "funnel", str(ds), "--format", "json")
    assert f"all decision records in the {n + 2} audit logs" in r.stdout
    pl.read_parquet(part).write_parquet(part, metadata={LOGS_KEY: "{not a list"})
    _fails(ds, 1, f"{part}: {LOGS_KEY}: expected a JSON list of log keys")


# -- bad datasets ----------------------------------------------------------------------------


def _copy(dataset: Path, tmp_path: Path) -> tuple[Path, Path]:
    out = tmp_path / "ds"
    shutil.copytree(dataset, out)
    part = sorted(out.glob("decisions/*/*/*.parquet"))[0]
    return out, part


def _fails(ds: Path, code: int, *needles: str) -> None:
    for args in (
        ("extract", str(ds), "--memory", str(ds.parent / "m")),
        ("stats", "funnel", str(ds)),
    ):
        r = run_cli(*args)
        assert r.returncode == code and r.stderr.count("\n") == 1, (args, r.stderr)
        assert "Traceback" not in r.stderr
        for n in needles:
            assert n in r.stderr, (args, r.stderr)
    assert not (ds.parent / "m").exists()


def test_a_part_missing_a_column(dataset: Path, tmp_path: Path) -> None:
    ds, part = _copy(dataset, tmp_path)
    pl.read_parquet(part).drop("resolution_method").write_parquet(part)
    _fails(ds, 1, f"{part}: resolution_method: column missing")


def test_a_part_with_a_wrong_type(dataset: Path, tmp_path: Path) -> None:
    ds, part = _copy(dataset, tmp_path)
    frame = pl.read_parquet(part)
    frame.with_columns(pl.col("line").cast(pl.String)).write_parquet(part)
    _fails(ds, 1, f"{part}: line: String values, expected Int64")


def test_a_part_that_is_not_parquet(dataset: Path, tmp_path: Path) -> None:
    ds, part = _copy(dataset, tmp_path)
    part.write_bytes(b"not parquet at all")
    _fails(ds, 1, f"{part}: not a readable parquet file")


def test_a_marker_of_another_version(dataset: Path, tmp_path: Path) -> None:
    ds, _ = _copy(dataset, tmp_path)
    marker = ds / "_sasctl_dataset.json"
    doc = json.loads(marker.read_text())
    marker.write_text(json.dumps({**doc, "version": 9}))
    _fails(ds, 1, f"{marker}: version: version 9; this sasctl reads version 1")


def test_a_directory_that_looks_like_a_dataset_but_is_not(dataset: Path, tmp_path: Path) -> None:
    ds, _ = _copy(dataset, tmp_path)
    (ds / "_sasctl_dataset.json").unlink()
    _fails(ds, 2, f"{ds}: has decisions/startups folders but no _sasctl_dataset.json")


def test_rows_outside_their_day_are_refused(dataset: Path, tmp_path: Path) -> None:
    ds, _ = _copy(dataset, tmp_path)
    days = sorted(ds.glob("decisions/platform_id=xplorer-b/date=*"))
    late = sorted(days[-1].glob("*.parquet"))[0]
    frame = pl.read_parquet(late)
    frame.with_columns(timestamp=pl.lit(1.0)).write_parquet(late)  # 1970, in a 2026 partition
    r = run_cli("extract", str(ds), "--memory", str(tmp_path / "m"))
    assert r.returncode == 1 and "out of time order" in r.stderr and ": timestamp: " in r.stderr
    assert not (tmp_path / "m").exists() or not any((tmp_path / "m").iterdir())


@pytest.mark.parametrize("seed", range(20))
def test_at_end_is_the_first_and_last_row_in_time_order(seed: int) -> None:
    import random

    from sasctl.extract.frame import at_end, in_order

    rnd = random.Random(seed)
    n = rnd.randint(1, 40)
    frame = pl.DataFrame(
        {
            "g": [rnd.randint(0, 3) for _ in range(n)],
            "timestamp": [rnd.choice([None, 1.0, 2.0, 3.0, rnd.random()]) for _ in range(n)],
            "file": [rnd.choice("ab") for _ in range(n)],
            "line": list(range(n)),
            "v": [f"v{i}" for i in range(n)],
        }
    ).sample(fraction=1.0, shuffle=True, seed=seed)
    for last in (False, True):
        got = at_end(frame.lazy(), ["g"], last).select("g", "v").collect().sort("g")
        pick = in_order("v").last() if last else in_order("v").first()
        want = frame.group_by("g").agg(pick).sort("g")
        assert got.equals(want), (last, frame)


def _shifted(log: Path, out: Path, days: int) -> Path:
    """`log` with every record moved `days` later (so its rows land in another partition)."""
    records = [orjson.loads(line) for line in log.read_bytes().splitlines()]
    for r in records:
        if isinstance(r.get("timestamp"), float | int):
            r["timestamp"] += days * 86_400
    out.write_bytes(b"".join(orjson.dumps(r) + b"\n" for r in records))
    return out


def test_m2_evidence_in_time_order_across_days(tmp_path: Path) -> None:
    # The hand logs' node-9 pattern, copied to three days whose file names sort against their
    # time (z < m < a): the evidence is gathered a day at a time and must come out in time order.
    hand = hand_logs(tmp_path / "hand")
    (tmp_path / "logs").mkdir()
    logs = [
        _shifted(p, tmp_path / "logs" / f"{name}_{p.name}", days)
        for name, days in (("z", 0), ("m", 1), ("a", 2))
        for p in hand
    ]
    export_logs(logs, tmp_path / "ds")
    a = run_extract(logs, tmp_path / "a", default_env(), ExtractOptions())
    b = run_extract([tmp_path / "ds"], tmp_path / "b", default_env(), ExtractOptions())
    assert _files(tmp_path / "a") == _files(tmp_path / "b") and a.logs == b.logs == len(logs)
    m2 = [json.loads(x) for x in (tmp_path / "b" / "M2_temporal_patterns.jsonl").open()]
    (node9,) = [p for p in m2 if p["node_id"] == 9]
    assert node9["evidence_seqs"] == [1, 2, 3] * 3 and node9["observations"] == 9
