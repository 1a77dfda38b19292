"""The stats baseline: what a competent analyst would write instead of `sasctl stats report`.

One polars scan of the JSONL logs (only the fields the tables read, an explicit schema), the
scenario patterns of the published classifier (sasctl/stats/scenarios.json) as polars regexes,
the report's tables as group-bys, the paper's tests with scipy, Figures 8-11 with matplotlib
(summarised above 200 points, as sasctl does, so both draw the same amount), a Markdown file.
No schema validation, no per-line error reporting, no sensitivity sweep: that is what makes it
a fair lower bound for the tables-and-figures part of the report.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import polars as pl

from sasctl.env import default_env

SCENARIOS = Path(__file__).resolve().parents[1] / "sasctl" / "stats" / "scenarios.json"
FAST = ("L3a_deterministic", "L3a_m3_preference")
POINTS = 200  # points drawn per box, bars drawn in Fig. 8

SCHEMA = {
    "_type": pl.String,
    "timestamp": pl.Float64,
    "platform_id": pl.String,
    "instruction": pl.String,
    "resolution_method": pl.String,
    "node_id": pl.Int64,
    "nav_outcome": pl.String,
    "validation": pl.Struct({"allowed": pl.Boolean}),
    "timing": pl.Struct({"resolve_ms": pl.Float64, "vlm_ms": pl.Float64}),
    "extra": pl.Struct({"start_pose": pl.List(pl.Float64), "xy_error_m": pl.Float64}),
}


def read(root: Path) -> pl.DataFrame:
    """Every decision under `root`, flat, with its session folder."""
    files = sorted(str(p) for p in root.rglob("*.jsonl"))
    d = pl.scan_ndjson(files, schema=SCHEMA, include_file_paths="file").filter(
        pl.col("_type") == "decision"
    )
    return d.select(
        "file",
        pl.col("file").str.extract(r"/(session_[^/]+)/").alias("session"),
        "timestamp",
        "platform_id",
        "instruction",
        "resolution_method",
        "node_id",
        "nav_outcome",
        pl.col("validation").struct.field("allowed"),
        pl.col("timing").struct.field("resolve_ms"),
        pl.col("timing").struct.field("vlm_ms"),
        pl.col("extra").struct.field("start_pose").list.get(0, null_on_oob=True).alias("x"),
        pl.col("extra").struct.field("start_pose").list.get(1, null_on_oob=True).alias("y"),
        pl.col("extra").struct.field("xy_error_m"),
    ).collect()


def classify(d: pl.DataFrame) -> pl.DataFrame:
    """scenario, expected node (nearest plant for S5) and correctness, as column expressions."""
    spec = json.loads(SCENARIOS.read_text())
    text = pl.col("instruction").str.to_lowercase().str.replace_all(r"[_\W]+", " ")
    scenario = pl.lit(None, dtype=pl.String)
    for s in reversed(spec["scenarios"]):
        scenario = (
            pl.when(text.str.contains(s["pattern"])).then(pl.lit(s["id"])).otherwise(scenario)
        )
    env = default_env()
    expected = pl.lit(None, dtype=pl.Int64)
    for s in spec["scenarios"]:
        if "expected_node" in s:
            target = pl.lit(s["expected_node"], dtype=pl.Int64)
        else:
            pois = sorted(
                (p for p in env.pois if p.class_name == s["expected_nearest_class"]),
                key=lambda p: p.obj_id,
            )
            dist = pl.concat_list(
                [(p.x - pl.col("x")) ** 2 + (p.y - pl.col("y")) ** 2 for p in pois]
            )
            nodes = {i: p.nearest_node_id for i, p in enumerate(pois)}
            target = dist.list.arg_min().replace_strict(nodes, default=None, return_dtype=pl.Int64)
        expected = pl.when(pl.col("scenario") == s["id"]).then(target).otherwise(expected)
    return (
        d.with_columns(scenario.alias("scenario"))
        .with_columns(expected.alias("expected"))
        .with_columns((pl.col("node_id") == pl.col("expected")).fill_null(False).alias("correct"))
    )


def _md(frame: pl.DataFrame) -> str:
    head = "| " + " | ".join(frame.columns) + " |\n|" + "---|" * frame.width + "\n"
    return head + "".join("| " + " | ".join(map(str, r)) + " |\n" for r in frame.iter_rows())


def _shown(values: list[float]) -> list[float]:
    if len(values) <= POINTS:
        return values
    v = sorted(values)
    return [v[round(i * (len(v) - 1) / (POINTS - 1))] for i in range(POINTS)]


def tables(d: pl.DataFrame) -> tuple[dict[str, pl.DataFrame], dict[str, object]]:
    """The report's tables and the numbers the figures and tests need."""
    fast = pl.col("resolution_method").is_in(FAST) & pl.col("allowed").fill_null(True)
    learn = d.filter(
        (pl.col("session") == "session_a")
        & (pl.col("platform_id") == "xplorer-c")
        & (pl.col("scenario") == "S3new")
        & (pl.col("resolution_method") == "L3b_vlm")
    )
    xfer = d.filter(
        (pl.col("session") == "session_b")
        & (pl.col("platform_id") == "xplorer-b")
        & pl.col("scenario").is_not_null()
    )
    m3 = xfer.filter(pl.col("resolution_method") == "L3a_m3_preference")
    out = {
        "funnel": d.group_by("scenario", "session").len().sort("scenario", "session"),
        "outside": d.filter(pl.col("scenario").is_null())
        .group_by("instruction", "session")
        .len()
        .sort("len", "instruction", descending=[True, False]),
        "fastpath": d.group_by("session").agg(fast=fast.sum(), n=pl.len()).sort("session"),
        "learning": learn.select(pl.len(), pl.col("vlm_ms").mean(), pl.col("correct").sum()),
        "transfer": xfer.group_by("scenario")
        .agg(
            n=pl.len(),
            correct=pl.col("correct").sum(),
            mean_ms=pl.col("resolve_ms").mean(),
            sd_ms=pl.col("resolve_ms").std(),
            complete=(pl.col("nav_outcome") == "mission_complete").sum(),
        )
        .sort("scenario"),
    }
    extra = {
        "learn": learn,
        "xfer": xfer,
        "vlm": learn["vlm_ms"].drop_nulls().to_list(),
        "m3": m3["resolve_ms"].drop_nulls().to_list(),
        "det": xfer.filter(pl.col("resolution_method") == "L3a_deterministic")["resolve_ms"]
        .drop_nulls()
        .to_list(),
    }
    return out, extra


def tests(x: dict[str, object]) -> pl.DataFrame:
    """Table 13 with scipy: Mann-Whitney, Shapiro-Wilk, Cohen's d, Fisher, Clopper-Pearson."""
    from scipy import stats as st

    vlm, m3, det = (np.asarray(x[k]) for k in ("vlm", "m3", "det"))
    xfer = x["xfer"]
    assert isinstance(xfer, pl.DataFrame)
    rows = [("mwu", *st.mannwhitneyu(vlm, m3, alternative="greater"))]
    rows.append(("mwu_det", *st.mannwhitneyu(det, m3, alternative="greater")))
    for name, v in (("sw_vlm", vlm), ("sw_m3", m3), ("sw_det", det)):
        rows.append((name, *st.shapiro(v)))
    pooled = math.sqrt(
        ((vlm.size - 1) * vlm.var(ddof=1) + (m3.size - 1) * m3.var(ddof=1))
        / (vlm.size + m3.size - 2)
    )
    rows.append(("cohen_d", (vlm.mean() - m3.mean()) / pooled, math.nan))
    ok = xfer["nav_outcome"] == "mission_complete"
    is_m3 = xfer["resolution_method"] == "L3a_m3_preference"
    is_det = xfer["resolution_method"] == "L3a_deterministic"
    table = [
        [int((ok & is_m3).sum()), int((~ok & is_m3).sum())],
        [int((ok & is_det).sum()), int((~ok & is_det).sum())],
    ]
    rows.append(("fisher", *st.fisher_exact(table)))
    k, n = int(xfer.filter(is_m3)["correct"].sum()), int(is_m3.sum())
    ci = st.binomtest(k, n).proportion_ci(method="exact")
    rows.append(("clopper_pearson", ci.low, ci.high))
    return pl.DataFrame(rows, schema=["test", "statistic", "p_or_high"], orient="row")


def figures(x: dict[str, object], out: Path) -> None:
    """Figures 8-11 with matplotlib (Agg), PNG and SVG."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    learn, xfer = x["learn"], x["xfer"]
    assert isinstance(learn, pl.DataFrame) and isinstance(xfer, pl.DataFrame)
    out.mkdir(parents=True, exist_ok=True)

    def save(fig: object, name: str) -> None:
        for ext in ("png", "svg"):
            fig.savefig(out / f"{name}.{ext}", dpi=150, bbox_inches="tight")  # type: ignore[attr-defined]
        plt.close(fig)  # type: ignore[arg-type]

    # Fig. 8: VLM time per bin of decisions, split by correctness, running consistency.
    size = max(1, -(-learn.height // POINTS))
    binned = (
        learn.with_row_index("i")
        .group_by((pl.col("i") // size).alias("bin"))
        .agg(secs=pl.col("vlm_ms").mean() / 1000, share=pl.col("correct").mean())
        .sort("bin")
    )
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    xs = (binned["bin"] * size).to_numpy()
    right = (binned["secs"] * binned["share"]).to_numpy()
    ax.bar(xs, right, width=size * 0.9, color="#0072B2")
    ax.bar(xs, binned["secs"].to_numpy() - right, width=size * 0.9, bottom=right, color="#D55E00")
    running = learn["correct"].cum_sum() / pl.int_range(1, learn.height + 1, eager=True)
    ax.twinx().plot(xs, running.gather(np.minimum(xs, learn.height - 1)).to_numpy(), marker="o")
    save(fig, "fig08_learning_cycle")
    # Fig. 9: resolve time per scenario, box plots with a strip of points.
    groups = (
        xfer.group_by("scenario", maintain_order=True).agg(pl.col("resolve_ms")).sort("scenario")
    )
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    values = [v.drop_nulls().to_list() for v in groups["resolve_ms"]]
    ax.boxplot(values, tick_labels=groups["scenario"].to_list(), showfliers=False)
    for i, v in enumerate(values, start=1):
        pts = _shown(v)
        ax.scatter(np.linspace(i - 0.15, i + 0.15, len(pts)), pts, s=10)
    save(fig, "fig09_resolve_times")
    # Fig. 10: L3b VLM vs L3a M3 time, log scale.
    fig, ax = plt.subplots(figsize=(7.2, 3.4))
    vlm, m3 = x["vlm"], x["m3"]
    assert isinstance(vlm, list) and isinstance(m3, list)
    ax.boxplot([vlm, m3], tick_labels=["L3b VLM", "L3a M3"], showfliers=False)
    for i, v in enumerate((vlm, m3), start=1):
        pts = _shown(v)
        ax.scatter(np.linspace(i - 0.15, i + 0.15, len(pts)), pts, s=10)
    ax.set_yscale("log")
    save(fig, "fig10_latency")
    # Fig. 11: navigation outcome per scenario, stacked.
    t = (
        xfer.group_by("scenario")
        .agg(done=(pl.col("nav_outcome") == "mission_complete").sum(), n=pl.len())
        .sort("scenario")
    )
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    ax.bar(t["scenario"].to_list(), t["done"].to_list(), color="#009E73")
    ax.bar(t["scenario"].to_list(), (t["n"] - t["done"]).to_list(), bottom=t["done"].to_list())
    save(fig, "fig11_navigation_outcomes")


def report(root: Path, out: Path) -> int:
    """Read, classify, tabulate, test, draw and write `out/report.md`; returns the decisions."""
    d = classify(read(root))
    tabs, extra = tables(d)
    tabs["tests"] = tests(extra)
    figures(extra, out / "figures")
    md = "".join(f"## {name}\n\n{_md(t)}\n" for name, t in tabs.items())
    (out / "report.md").write_text(md)
    return d.height
