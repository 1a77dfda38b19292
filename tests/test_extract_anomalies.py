"""M5 anomaly lists (a bit mask joined to the 32 lists) equal the five conditions read directly."""

from __future__ import annotations

import itertools

import polars as pl

from sasctl.extract.m5 import ANOMALIES, anomaly_lists, anomaly_tests


def _direct(d: pl.DataFrame) -> list[list[str]]:
    flags = [pl.when(t).then(pl.lit(n)) for t, n in zip(anomaly_tests(), ANOMALIES, strict=True)]
    return d.select(pl.concat_list(flags).list.drop_nulls().alias("a"))["a"].to_list()


def test_every_combination_of_inputs_and_nulls() -> None:
    status = [None, "ok", "bad"]
    rows = list(
        itertools.product(status, status, [None, True, False], [None, 0, 2], [None, True, False],
                          [None, "escalated", "L3b_vlm"])
    )  # fmt: skip
    d = pl.DataFrame(
        rows,
        schema={
            "vlm_parse_status": pl.String,
            "confirmation_parse_status": pl.String,
            "confirmed": pl.Boolean,
            "reroute_count": pl.Int64,
            "allowed": pl.Boolean,
            "resolution_method": pl.String,
        },
        orient="row",
    )
    got = anomaly_lists(d).to_list()
    assert got == _direct(d)
    assert {len(a) for a in got} == set(range(len(ANOMALIES) + 1))


def test_no_rows() -> None:
    d = pl.DataFrame(schema={c: pl.String for c in ("vlm_parse_status", "confirmation_parse_status",
                     "resolution_method")} | {"confirmed": pl.Boolean, "reroute_count": pl.Int64,
                     "allowed": pl.Boolean})  # fmt: skip
    assert anomaly_lists(d).len() == 0
