"""Columnar baselines for bench_extract: M3 and M5 by a DuckDB query and by a polars script.

What a competent user would write instead of `sasctl extract` when only the operator
preferences (M3) and the task history (M5) are wanted: let the engine read every NDJSON file
with an explicit schema of the few fields needed, group in the engine, and finish the handful
of per-key rows in Python. The instruction key is the resolver's (`sasctl.text.instruction_key`),
computed once per distinct instruction as any user would (it is a tokeniser, not SQL). Both
write M3 and M5 as JSONL; bench_extract checks that they equal sasctl's files record for record,
so the comparison is between programs computing the same thing (sasctl computes M1, M2 and M4
besides, which the baselines skip: the comparison favours them).

Time order is (timestamp, file, position in the file), as in sasctl.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import orjson

from sasctl.audit.discover import discover
from sasctl.env import Promotion
from sasctl.extract.m3 import MAX_EXAMPLES, RESOLVED, VLM
from sasctl.extract.m5 import ANOMALIES
from sasctl.text import instruction_key

M5_FIELDS = (
    "anomalies",
    "confidence",
    "confirmation_method",
    "confirmed",
    "duration_s",
    "instruction",
    "node_id",
    "node_name",
    "outcome",
    "platform_id",
    "resolution_method",
    "signature_type",
    "timestamp",
    "vlm_ms",
)


def keys_of(instructions: list[str]) -> dict[str, str]:
    """Instruction -> M3 key (space-joined sorted content tokens)."""
    return {t: " ".join(instruction_key(t)) for t in instructions}


def finish_m3(
    per_key: list[tuple[str, int, float | None, float | None, str, list[str]]],
    dominant: dict[str, tuple[int, int, int]],
    methods: list[tuple[str, str, int]],
    promotion: Promotion,
) -> list[dict[str, Any]]:
    """M3 records from grouped rows: per_key (key, frequency, first, last, last method,
    examples), dominant (key -> node, count, L3b count) and (key, method, count)."""
    dist: dict[str, dict[str, int]] = {}
    for key, method, n in sorted(methods):
        dist.setdefault(key, {})[method] = n
    rows = []
    for key, freq, first, last, last_method, examples in per_key:
        node, dom_n, dom_vlm = dominant[key]
        consistency = dom_n / freq
        rec = {
            "consistency": round(consistency, 2),
            "frequency": freq,
            "instruction_examples": sorted(set(examples), key=lambda t: (len(t), t))[:MAX_EXAMPLES],
            "instruction_key": key.split(),
            "last_resolution_method": last_method,
            "last_seen": last,
            "method_distribution": dist[key],
            "ready_for_l3a_promotion": promotion.admits(freq, consistency, dom_vlm),
            "resolved_node_id": node,
        }
        rows.append(((-freq, first if first is not None else float("inf"), key), rec))
    return [r for _, r in sorted(rows, key=lambda kr: kr[0])]


def _write_jsonl(path: Path, records: list[dict[str, Any]]) -> None:
    path.write_bytes(
        b"".join(orjson.dumps(r, option=orjson.OPT_SORT_KEYS) + b"\n" for r in records)
    )


# ---- DuckDB ---------------------------------------------------------------------------------

_DUCK_COLUMNS = {
    "_type": "VARCHAR",
    "timestamp": "DOUBLE",
    "platform_id": "VARCHAR",
    "instruction": "VARCHAR",
    "resolution_method": "VARCHAR",
    "node_id": "BIGINT",
    "node_name": "VARCHAR",
    "nav_outcome": "VARCHAR",
    "reroute_count": "BIGINT",
    "validation": "STRUCT(allowed BOOLEAN)",
    "timing": "STRUCT(nav_total_s DOUBLE, vlm_ms DOUBLE)",
    "confirmation": "STRUCT(confirmed BOOLEAN, confidence VARCHAR, confirmation_method VARCHAR,"
    " signature_type VARCHAR, parse_status VARCHAR)",
    "vlm_response": "STRUCT(parse_status VARCHAR)",
}

_DUCK_ANOMALY_TESTS = (
    "(vlm_parse IS NOT NULL AND vlm_parse <> 'ok')"
    " OR (conf_parse IS NOT NULL AND conf_parse <> 'ok')",
    "confirmed IS NOT DISTINCT FROM false",
    "coalesce(reroute_count, 0) > 0",
    "allowed IS NOT DISTINCT FROM false",
    "resolution_method IS NOT DISTINCT FROM 'escalated'",
)


def extract_duckdb(paths: list[str], out: Path, promotion: Promotion) -> int:
    """M3 and M5 of the logs under `paths` by DuckDB; returns the number of decisions."""
    import duckdb

    files = [str(p) for p in discover(paths)]
    con = duckdb.connect()
    cols = ", ".join(f"{k!r}: {v!r}" for k, v in _DUCK_COLUMNS.items()).replace('"', "'")
    con.execute(
        f"""CREATE TABLE d AS
        SELECT timestamp, coalesce(platform_id, 'unknown') AS platform_id, instruction,
               resolution_method, node_id, node_name, nav_outcome, reroute_count,
               validation.allowed AS allowed, timing.nav_total_s AS nav_total_s,
               timing.vlm_ms AS vlm_ms, confirmation.confirmed AS confirmed,
               confirmation.confidence AS confidence,
               confirmation.confirmation_method AS confirmation_method,
               confirmation.signature_type AS signature_type,
               confirmation.parse_status AS conf_parse, vlm_response.parse_status AS vlm_parse,
               filename, ord
        FROM (SELECT *, row_number() OVER () AS ord
              FROM read_ndjson(?, columns = {{{cols}}}, filename = true))
        WHERE _type = 'decision'""",
        [files],
    )
    n = con.execute("SELECT count(*) FROM d").fetchone()
    tests = zip(_DUCK_ANOMALY_TESTS, ANOMALIES, strict=True)
    flags = ", ".join(f"CASE WHEN {t} THEN '{name}' END" for t, name in tests)
    out.mkdir(parents=True, exist_ok=True)
    con.execute(
        f"""COPY (SELECT list_filter([{flags}], lambda x: x IS NOT NULL) AS anomalies, confidence,
                   confirmation_method, confirmed, nav_total_s AS duration_s, instruction,
                   node_id, node_name, nav_outcome AS outcome, platform_id, resolution_method,
                   signature_type, timestamp, vlm_ms
            FROM d ORDER BY timestamp NULLS LAST, filename, ord)
        TO '{out / "M5_task_history.jsonl"}' (FORMAT json)"""
    )
    resolved = ", ".join(f"'{m}'" for m in RESOLVED)
    con.execute(
        f"""CREATE TABLE r AS SELECT instruction, resolution_method, node_id, timestamp,
               filename, ord
            FROM d WHERE node_id >= 0 AND instruction IS NOT NULL
              AND resolution_method IN ({resolved}) AND coalesce(allowed, true)"""
    )
    texts = [t for (t,) in con.execute("SELECT DISTINCT instruction FROM r").fetchall()]
    con.execute("CREATE TABLE k (instruction VARCHAR, key VARCHAR)")
    con.executemany("INSERT INTO k VALUES (?, ?)", list(keys_of(texts).items()))
    con.execute(
        "CREATE TABLE rk AS SELECT r.*, k.key FROM r JOIN k USING (instruction) WHERE key <> ''"
    )
    per_key = con.execute(
        """SELECT key, count(*), min(timestamp), max(timestamp),
                  arg_max(resolution_method,
                          row(coalesce(timestamp, 'inf'::DOUBLE), filename, ord)),
                  list(DISTINCT instruction)
           FROM rk GROUP BY key"""
    ).fetchall()
    dominant = {
        key: (node, cnt, vlm)
        for key, node, cnt, vlm in con.execute(
            f"""SELECT key, node_id, n, vlm FROM (
                  SELECT key, node_id, count(*) AS n,
                         count(*) FILTER (WHERE resolution_method = '{VLM}') AS vlm,
                         row_number() OVER (PARTITION BY key ORDER BY count(*) DESC, node_id) AS rk
                  FROM rk GROUP BY key, node_id) WHERE rk = 1"""
        ).fetchall()
    }
    methods = con.execute("SELECT key, resolution_method, count(*) FROM rk GROUP BY ALL").fetchall()
    _write_jsonl(
        out / "M3_operator_preferences.jsonl", finish_m3(per_key, dominant, methods, promotion)
    )
    return int(n[0]) if n else 0


# ---- polars ---------------------------------------------------------------------------------


def extract_polars(paths: list[str], out: Path, promotion: Promotion) -> int:
    """M3 and M5 of the logs under `paths` by a polars lazy query; returns the decisions."""
    import polars as pl

    files = [str(p) for p in discover(paths)]
    s = pl.String
    schema = {
        "_type": s,
        "timestamp": pl.Float64,
        "platform_id": s,
        "instruction": s,
        "resolution_method": s,
        "node_id": pl.Int64,
        "node_name": s,
        "nav_outcome": s,
        "reroute_count": pl.Int64,
        "validation": pl.Struct({"allowed": pl.Boolean}),
        "timing": pl.Struct({"nav_total_s": pl.Float64, "vlm_ms": pl.Float64}),
        "confirmation": pl.Struct(
            {
                "confirmed": pl.Boolean,
                "confidence": s,
                "confirmation_method": s,
                "signature_type": s,
                "parse_status": s,
            }
        ),
        "vlm_response": pl.Struct({"parse_status": s}),
    }
    c = pl.col
    d = (
        pl.scan_ndjson(files, schema=schema, include_file_paths="file", row_index_name="ord")
        .filter(c("_type") == "decision")
        .unnest("validation", "timing", "confirmation")
        .with_columns(
            c("platform_id").fill_null("unknown"),
            vlm_parse=c("vlm_response").struct.field("parse_status"),
        )
        .sort(["timestamp", "file", "ord"], nulls_last=True, maintain_order=True)
        .collect()
    )

    def bad(col: str) -> pl.Expr:
        return c(col).is_not_null() & (c(col) != "ok")

    tests = (
        bad("vlm_parse") | bad("parse_status"),
        c("confirmed").eq_missing(False),
        c("reroute_count").fill_null(0) > 0,
        c("allowed").eq_missing(False),
        c("resolution_method").eq_missing("escalated"),
    )
    flags = [pl.when(t).then(pl.lit(name)) for t, name in zip(tests, ANOMALIES, strict=True)]
    out.mkdir(parents=True, exist_ok=True)
    d.select(
        anomalies=pl.concat_list(flags).list.drop_nulls(),
        confidence="confidence",
        confirmation_method="confirmation_method",
        confirmed="confirmed",
        duration_s="nav_total_s",
        instruction="instruction",
        node_id="node_id",
        node_name="node_name",
        outcome="nav_outcome",
        platform_id="platform_id",
        resolution_method="resolution_method",
        signature_type="signature_type",
        timestamp="timestamp",
        vlm_ms="vlm_ms",
    ).write_ndjson(out / "M5_task_history.jsonl")
    r = d.filter(
        (c("node_id") >= 0)
        & c("instruction").is_not_null()
        & c("resolution_method").is_in(RESOLVED)
        & c("allowed").fill_null(True)
    )
    texts = r["instruction"].unique().to_list()
    r = r.with_columns(key=c("instruction").replace_strict(keys_of(texts))).filter(c("key") != "")
    per_key = r.group_by("key").agg(
        pl.len(),
        c("timestamp").min().alias("first"),
        c("timestamp").max().alias("last"),
        c("resolution_method").last(),
        c("instruction").unique(),
    )
    nodes = r.group_by("key", "node_id").agg(n=pl.len(), vlm=(c("resolution_method") == VLM).sum())
    dominant = {
        k: (node, n, vlm)
        for k, node, n, vlm in nodes.sort(["key", "n", "node_id"], descending=[False, True, False])
        .group_by("key", maintain_order=True)
        .first()
        .iter_rows()
    }
    methods = list(r.group_by("key", "resolution_method").len().iter_rows())
    m3 = finish_m3(list(per_key.iter_rows()), dominant, methods, promotion)
    _write_jsonl(out / "M3_operator_preferences.jsonl", m3)
    return d.height
