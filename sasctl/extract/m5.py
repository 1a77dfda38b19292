"""M5 task history (§5.2): one compact summary per decision, `platform_id` kept."""

from __future__ import annotations

import polars as pl

from sasctl.audit.record import Method

# Anomaly flags, in the order they are listed: a VLM reply (navigation or confirmation) that did
# not parse, a failed visual confirmation, a reroute, a contract block, a failed escalation
# (schema 2.1 `escalated`: the L3b call returned no usable answer).
ANOMALIES = (
    "vlm_parse_error",
    "confirmation_failed",
    "rerouted",
    "validation_blocked",
    "escalation_failed",
)


def _not_ok(col: str) -> pl.Expr:
    return pl.col(col).is_not_null() & (pl.col(col) != "ok")


def anomaly_tests() -> tuple[pl.Expr, ...]:
    """One condition per name of ANOMALIES, in its order (a null condition is false)."""
    return (
        _not_ok("vlm_parse_status") | _not_ok("confirmation_parse_status"),
        pl.col("confirmed").eq_missing(False),
        pl.col("reroute_count").fill_null(0) > 0,
        pl.col("allowed").eq_missing(False),
        pl.col("resolution_method").eq_missing(Method.ESCALATED.value),
    )


_MASK = "__anomaly_mask"


def _flag_lists() -> pl.DataFrame:
    """Every combination of flags as a bit mask -> its list of names (in ANOMALIES' order)."""
    masks = range(1 << len(ANOMALIES))
    return pl.DataFrame(
        {
            _MASK: list(masks),
            "anomalies": [[n for i, n in enumerate(ANOMALIES) if m >> i & 1] for m in masks],
        },
        schema={_MASK: pl.Int32, "anomalies": pl.List(pl.String)},
    )


def anomaly_lists(d: pl.DataFrame) -> pl.Series:
    """The anomaly names of every row, as a bit mask joined to the 32 possible lists (a list per
    row built from five conditionals costs ten times as much at fleet scale)."""
    bits = (t.fill_null(False).cast(pl.Int32) * (1 << i) for i, t in enumerate(anomaly_tests()))
    mask = sum(bits, start=pl.lit(0, pl.Int32))
    return (
        d.select(mask.alias(_MASK))
        .join(_flag_lists(), on=_MASK, how="left", maintain_order="left")
        .get_column("anomalies")
    )


def extract_m5(d: pl.DataFrame) -> pl.DataFrame:
    """The M5 frame, in time order, with the published file's field names."""
    return d.select(
        "timestamp",
        platform_id=pl.col("platform"),
        instruction="instruction",
        resolution_method="resolution_method",
        node_id="node_id",
        node_name="node_name",
        outcome="nav_outcome",
        duration_s="nav_total_s",
        vlm_ms="vlm_ms",
        confirmed="confirmed",
        confidence="confirmation_confidence",
        confirmation_method="confirmation_method",
        signature_type="signature_type",
        anomalies=anomaly_lists(d),
        # The join keys back to the audit record (written to parquet, not to the JSONL).
        file="file",
        line="line",
        session_id="session_id",
    )
