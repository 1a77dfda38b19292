"""Figures 8–11 (and the sensitivity heat map): headless matplotlib, PNG and SVG, byte-stable.

Figures are built with the object API (`matplotlib.figure.Figure`), so no global pyplot state
and no display are needed; `savefig` renders with Agg. Colours are the Okabe–Ito palette, and
every colour distinction is doubled by a hatch or a marker so the figures survive greyscale.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib as mpl
import polars as pl
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle

from sasctl.audit.record import Outcome
from sasctl.fileio import write_atomic
from sasctl.stats import tables as t
from sasctl.stats.data import Analysis, sample
from sasctl.stats.results import Results

if TYPE_CHECKING:  # types only: the sweep (and the resolver it runs) is not needed to draw
    from sasctl.stats.sensitivity import Sensitivity

# Okabe & Ito (2008), safe for the common colour-vision deficiencies.
BLUE = "#0072B2"
VERMILLION = "#D55E00"
SKY = "#56B4E9"
GREEN = "#009E73"
ORANGE = "#E69F00"
PURPLE = "#CC79A7"
GREY = "#999999"
BLACK = "#000000"

MEDIAN = {"color": BLACK, "linewidth": 1.5}
STYLE: Any = {  # typed Any: matplotlib types rcParams keys as a Literal union
    "svg.hashsalt": "sasctl",  # stable element ids: same inputs, byte-identical SVG
    "svg.fonttype": "none",  # keep text as <text>: searchable, smaller, screen-reader friendly
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.spines.top": False,
    "axes.spines.right": False,
}


@dataclass(frozen=True, slots=True)
class FigureOptions:
    """How figures are written: raster resolution and whether a PDF goes beside PNG and SVG."""

    dpi: int = 150
    pdf: bool = False


@dataclass(frozen=True, slots=True)
class FigureFile:
    """One written figure: its stem, caption and the files."""

    name: str
    caption: str
    files: tuple[Path, ...]


# Metadata that would make two runs differ (dates, software versions) is left out.
META: dict[str, dict[str, None]] = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "ModDate": None, "Creator": None, "Producer": None},
}


def save(
    fig: Figure, out_dir: Path, name: str, caption: str, opts: FigureOptions = FigureOptions()
) -> FigureFile:
    """Write `name.png`, `name.svg` (and `name.pdf`) atomically; no timestamps in any."""
    paths = []
    exts = ("png", "svg", "pdf") if opts.pdf else ("png", "svg")
    with mpl.rc_context(STYLE):
        for ext in exts:
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, dpi=opts.dpi, metadata=META[ext], bbox_inches="tight")
            path = out_dir / f"{name}.{ext}"
            write_atomic(path, buf.getvalue())
            paths.append(path)
    return FigureFile(name, caption, tuple(paths))


def _figure(width: float, height: float) -> Figure:
    with mpl.rc_context(STYLE):
        return Figure(figsize=(width, height), layout="constrained")


# Beyond these sizes a figure summarises instead of drawing every decision: a fleet's million
# decisions would otherwise be a million bars (the issue measured a 73 MB SVG). The paper's
# sessions stay far below both, so their figures are drawn point by point, byte for byte as before.
MAX_BARS = t.MAX_BARS  # Fig. 8: more decisions than this are binned by decision index
MAX_POINTS = 200  # strip plots: more values per box than this show MAX_POINTS order statistics


def learning_bin(le: t.Learning) -> int:
    """Decisions per bar of Fig. 8: 1 up to MAX_BARS decisions, else enough for <= MAX_BARS bars."""
    n = le.n
    return 1 if n <= MAX_BARS else -(-n // MAX_BARS)


def _learning_bars(ax: Any, le: t.Learning) -> tuple[list[int], list[float]]:
    """One bar per decision, coloured by correctness and labelled with its node."""
    xs = [r.decision for r in le.rows]
    secs = [(r.vlm_ms or 0.0) / 1000 for r in le.rows]
    colours = [BLUE if r.correct else VERMILLION for r in le.rows]
    hatches = ["" if r.correct else "//" for r in le.rows]
    bars = ax.bar(xs, secs, color=colours, edgecolor=BLACK, linewidth=0.6)
    for bar, h in zip(bars, hatches, strict=True):
        bar.set_hatch(h)
    for x, s, r in zip(xs, secs, le.rows, strict=True):
        ax.annotate(f"node {r.node_id}", (x, s), ha="center", va="bottom", fontsize=7)
    return xs, secs


def _learning_bins(ax: Any, le: t.Learning) -> tuple[list[int], list[float]]:
    """One bar per bin of consecutive decisions (`Learning.bins`): the bin's mean VLM time,
    split by the share of its decisions that were correct. Returns the bins' last decisions
    and means."""
    ends = [b.last for b in le.bins]
    means = [b.vlm_s for b in le.bins]
    centres = [(b.first + b.last) / 2 for b in le.bins]
    widths = [(b.last - b.first + 1) * 0.9 for b in le.bins]
    shares = [b.share for b in le.bins]
    right = [m * s for m, s in zip(means, shares, strict=True)]
    wrong = [m - r for m, r in zip(means, right, strict=True)]
    ax.bar(centres, right, width=widths, color=BLUE, edgecolor=BLACK, linewidth=0.4)
    ax.bar(centres, wrong, width=widths, bottom=right, color=VERMILLION, edgecolor=BLACK,
           hatch="//", linewidth=0.4)  # fmt: skip
    return ends, means


def learning_figure(le: t.Learning) -> Figure:
    """Fig. 8: VLM time per decision (correct/incorrect), running consistency vs threshold.

    Above MAX_BARS decisions the bars are bins of consecutive decisions (see `learning_bin`)."""
    size = learning_bin(le)
    with mpl.rc_context(STYLE):
        fig = _figure(6.4, 3.4)
        ax = fig.add_subplot()
        if size == 1:
            xs, secs = _learning_bars(ax, le)
        else:
            xs, secs = _learning_bins(ax, le)
        ax.axhline(le.vlm_ms.mean / 1000, color=GREY, linestyle=":", linewidth=1)
        if size == 1:  # one tick per decision; bins keep matplotlib's ticks
            ax.set_xticks(xs)
        ax.set_xlabel("decision (log order)")
        ax.set_ylabel(
            "L3b VLM inference time (s)"
            if size == 1
            else f"mean L3b VLM time per {size:,} decisions (s)"
        )
        ax.set_ylim(0, max(secs) * 1.25 if secs else 1)
        ax2 = ax.twinx()
        ax2.spines["right"].set_visible(True)
        running = []
        if size == 1:
            hits = 0
            for i, r in enumerate(le.rows):
                hits += r.node_id == le.dominant_node
                running.append(hits / (i + 1))
        else:  # the consistency after each bin's last decision
            running = [b.consistency for b in le.bins]
        ax2.plot(xs, running, color=ORANGE, marker="o", linewidth=1.5)
        p = le.promotion
        ax2.axhline(p.min_consistency, color=ORANGE, linestyle="--", linewidth=1)
        ax2.set_ylim(0, 1.05)
        ax2.set_ylabel("running consistency (to the dominant node)")
        if le.n >= p.min_frequency:
            ax.axvline(p.min_frequency + 0.5, color=GREY, linestyle="-.", linewidth=0.8)
        share = "" if size == 1 else " (share of bin)"
        ax.legend(
            handles=[
                Patch(
                    facecolor=BLUE,
                    edgecolor=BLACK,
                    label=f"node {le.dominant_node} (dominant){share}",
                ),
                Patch(
                    facecolor=VERMILLION, edgecolor=BLACK, hatch="//", label=f"other node{share}"
                ),
                mpl.lines.Line2D([], [], color=GREY, linestyle=":", label="mean VLM time"),
                mpl.lines.Line2D(
                    [], [], color=ORANGE, marker="o", label="running consistency (right axis)"
                ),
                mpl.lines.Line2D(
                    [],
                    [],
                    color=ORANGE,
                    linestyle="--",
                    label=f"promotion threshold {p.min_consistency:.2f}",
                ),
                mpl.lines.Line2D(
                    [], [], color=GREY, linestyle="-.", label=f"frequency ≥ {p.min_frequency}"
                ),
            ],
            # Below the axes: inside, it covered the bars it explains.
            loc="upper center",
            bbox_to_anchor=(0.5, -0.18),
            ncol=3,
            fontsize=7,
            frameon=False,
        )
        ax.set_title(f"Learning cycle: {le.instruction!r}\n({le.selection.describe()})")
        return fig


def shown(values: Sequence[float]) -> list[float]:
    """The values a strip plot draws: all of them up to MAX_POINTS, else MAX_POINTS order
    statistics at evenly spaced ranks (min and max included), so the summary is deterministic
    and keeps the distribution's shape."""
    if len(values) <= MAX_POINTS:
        return list(values)
    ranked = sorted(values)
    last = len(ranked) - 1
    return [ranked[round(i * last / (MAX_POINTS - 1))] for i in range(MAX_POINTS)]


def _count(n: int) -> str:
    """`n=14`, or `n=48,000` and `(200 shown)` below it when the strip plot summarises."""
    return f"n={n}" if n <= MAX_POINTS else f"n={n:,}\n({MAX_POINTS} shown)"


def _per_scenario(
    a: Analysis, frame: pl.LazyFrame, column: str
) -> tuple[list[str], list[Sequence[float]]]:
    labels: list[str] = []
    values: list[Sequence[float]] = []
    for s in a.scenarios.scenarios:
        v = sample(frame.filter(pl.col("scenario") == s.id), column)
        if v:
            labels.append(f"{s.id}\n{s.label}\n{_count(len(v))}")
            values.append(v)
    return labels, values


# The golden ratio's fractional part: x offsets from its multiples never line up, so summarised
# points (sorted by value) do not draw a diagonal.
_PHI = 0.6180339887498949


def _strip(ax: object, values: Sequence[Sequence[float]], colour: str) -> None:
    # Deterministic jitter (no RNG): points spread evenly across the box width.
    for i, all_vs in enumerate(values, start=1):
        vs = shown(all_vs)
        k = len(vs)
        if k == len(all_vs):
            xs = [i - 0.15 + 0.3 * j / max(k - 1, 1) for j in range(k)]
        else:
            xs = [i - 0.15 + 0.3 * ((j * _PHI) % 1.0) for j in range(k)]
        ax.scatter(xs, vs, s=10, color=colour, edgecolor=BLACK, linewidth=0.3, zorder=3)  # type: ignore[attr-defined]


def resolve_figure(a: Analysis, r: t.Transfer) -> Figure:
    """Fig. 9: L3a resolve-time box plots per scenario on the transfer robot."""
    frame = r.selection.apply(a.decisions)
    labels, values = _per_scenario(a, frame, "resolve_ms")
    with mpl.rc_context(STYLE):
        fig = _figure(6.4, 3.4)
        ax = fig.add_subplot()
        ax.boxplot(values, tick_labels=labels, widths=0.5, showfliers=False, medianprops=MEDIAN)
        _strip(ax, values, SKY)
        ax.set_ylabel("L3a resolve time (ms)")
        ax.set_title(f"Transfer verification: resolve time per scenario ({r.selection.describe()})")
        return fig


def latency_figure(a: Analysis, lat: t.Latency) -> Figure:
    """Fig. 10: (a) log-scale box plot of L3b VLM vs L3a M3 times, (b) the statistics table."""
    vlm = sample(lat.l3b.selection.apply(a.decisions), lat.l3b.column)
    m3 = sample(lat.l3a.selection.apply(a.decisions), lat.l3a.column)
    with mpl.rc_context(STYLE):
        fig = _figure(7.2, 3.4)
        ax, tab = fig.subplots(1, 2, width_ratios=[1.1, 1])
        ax.boxplot(
            [vlm, m3],
            tick_labels=[
                f"{lat.l3b.label}\n{_count(len(vlm))}",
                f"{lat.l3a.label}\n{_count(len(m3))}",
            ],
            widths=0.5,
            showfliers=False,
            medianprops=MEDIAN,
        )
        _strip(ax, [vlm, m3], PURPLE)
        ax.set_yscale("log")
        ax.set_ylabel("time per decision (ms, log scale)")
        ax.set_title("(a) L3b VLM inference vs L3a M3 resolve")
        b, m = lat.l3b.stats, lat.l3a.stats
        cells = [
            ["n", f"{b.n}", f"{m.n}"],
            ["mean (ms)", f"{b.mean:,.0f}", f"{m.mean:.3f}"],
            ["SD (ms, n−1)", f"{b.sd:,.0f}", f"{m.sd:.3f}"],
            ["min (ms)", f"{b.min:,.0f}", f"{m.min:.3f}"],
            ["max (ms)", f"{b.max:,.0f}", f"{m.max:.3f}"],
            ["speedup", f"{lat.speedup:,.0f}×", ""],
        ]
        tab.axis("off")
        table = tab.table(
            cellText=cells,
            colLabels=["", lat.l3b.label.replace(" (", "\n("), lat.l3a.label.replace(" (", "\n(")],
            loc="center",
        )
        table.auto_set_font_size(False)
        table.set_fontsize(8)
        table.scale(1, 1.4)
        tab.set_title("(b) statistics")
        return fig


def outcome_figure(r: t.Transfer) -> Figure:
    """Fig. 11: navigation outcome per scenario (completed vs missed), stacked."""
    rows = [x for x in r.rows if x.scenario]
    labels = [x.scenario or "" for x in rows]
    done = [x.nav_success for x in rows]
    missed = [x.n - x.nav_success for x in rows]
    total = next((x for x in r.rows if x.category == "Total"), None)
    with mpl.rc_context(STYLE):
        fig = _figure(6.4, 3.4)
        ax = fig.add_subplot()
        ax.bar(
            labels,
            done,
            color=GREEN,
            edgecolor=BLACK,
            linewidth=0.6,
            label=Outcome.MISSION_COMPLETE.value,
        )
        ax.bar(
            labels,
            missed,
            bottom=done,
            color=VERMILLION,
            edgecolor=BLACK,
            hatch="//",
            linewidth=0.6,
            label=Outcome.MISSED.value,
        )
        for i, (d, m) in enumerate(zip(done, missed, strict=True)):
            ax.annotate(f"{d}/{d + m}", (i, d + m), ha="center", va="bottom", fontsize=8)
        ax.set_ylabel("decisions")
        ax.set_xlabel("scenario")
        ax.set_ylim(0, max((d + m for d, m in zip(done, missed, strict=True)), default=1) * 1.2)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
        title = f"Navigation outcome per scenario ({r.selection.describe()})"
        if total:
            title += (
                f"\nsemantic accuracy {total.correct}/{total.n}, "
                f"navigation completion {total.nav_success}/{total.n}"
            )
        ax.set_title(title)
        return fig


def sensitivity_figure(s: Sensitivity) -> Figure:
    """Sensitivity: (a) fast path vs Step-0 threshold, (b) heat map over promotion criteria."""
    with mpl.rc_context(STYLE):
        fig = _figure(7.6, 3.6)
        ax, hm = fig.subplots(1, 2, width_ratios=[1, 1.3])
        ts = [r.threshold for r in s.thresholds]
        ax.plot(ts, [r.rate for r in s.thresholds], color=BLUE, marker="o", label="all records")
        ax.plot(
            ts,
            [r.subset_rate for r in s.thresholds],
            color=ORANGE,
            marker="s",
            linestyle="--",
            label="scenario subset",
        )
        ax.axvline(s.policy_threshold, color=GREY, linestyle=":", linewidth=1)
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("Step-0 Jaccard threshold")
        ax.set_ylabel("fast-path rate (L3a share)")
        for r in s.thresholds:
            if r.different_node:
                ax.annotate(f"Δ{r.different_node}", (r.threshold, r.rate), fontsize=6,
                            xytext=(0, 5), textcoords="offset points", ha="center")  # fmt: skip
        ax.legend(fontsize=7, loc="lower left")
        ax.set_title("(a) threshold (logged digests)")
        cell = {
            (r.min_frequency, r.min_consistency): (r.rate, r.different_node) for r in s.promotion
        }
        freqs = sorted({f for f, _ in cell if f is not None})
        cons = sorted({c for _, c in cell if c is not None})
        z = [[cell[(f, c)][0] for f in freqs] for c in cons]
        rates = [x for row in z for x in row]
        # Scale to the data (at least 10 points wide) so small differences stay visible.
        lo, hi = min(rates), max(rates)
        pad = max(0.0, 0.1 - (hi - lo)) / 2
        lo, hi = max(0.0, lo - pad), min(1.0, hi + pad)
        im = hm.imshow(z, cmap="cividis", vmin=lo, vmax=hi, aspect="auto", origin="lower")
        pol = s.policy_promotion
        if pol.min_frequency in freqs and pol.min_consistency in cons:
            j, i = freqs.index(pol.min_frequency), cons.index(pol.min_consistency)
            hm.add_patch(
                Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor=VERMILLION, linewidth=2)
            )
        hm.set_xticks(range(len(freqs)), [str(f) for f in freqs])
        hm.set_yticks(range(len(cons)), [f"{c:.1f}" for c in cons])
        hm.set_xlabel("min_frequency")
        hm.set_ylabel("min_consistency")
        for i, c in enumerate(cons):
            for j, f in enumerate(freqs):
                rate, diff = cell[(f, c)]
                hm.text(j, i, f"{rate:.0%}\nΔ{diff}", ha="center", va="center", fontsize=5.5,
                        color=BLACK if rate > (lo + hi) / 2 else "#FFFFFF")  # fmt: skip
        fig.colorbar(im, ax=hm, label="fast-path rate (all records)")
        hm.set_title("(b) promotion criteria (M3 re-extracted; box: policy)")
        return fig


def _bin_note(le: t.Learning) -> str:
    """What Fig. 8's caption adds when its bars are bins (nothing when they are decisions)."""
    size = learning_bin(le)
    if size == 1:
        return ""
    return (
        f" ({le.n:,} decisions in bins of {size:,}: each bar is a bin's mean VLM time, "
        "split by the share of its decisions to the dominant node)"
    )


def _points_note(counts: Iterable[int]) -> str:
    """What a strip plot's caption adds when a box has more values than it draws as points."""
    if all(n <= MAX_POINTS for n in counts):
        return ""
    return (
        f" (points: every value up to {MAX_POINTS} per box; a larger box shows {MAX_POINTS} "
        "evenly spaced order statistics, min and max included)"
    )


def write_figures(
    res: Results,
    out_dir: Path,
    sens: Sensitivity | None = None,
    opts: FigureOptions = FigureOptions(),
) -> tuple[FigureFile, ...]:
    """Write Figures 8–11 for whatever tables these logs support (and the sensitivity map)."""
    a = res.analysis
    done = []
    if res.learning:
        done.append(
            save(
                learning_figure(res.learning),
                out_dir,
                "fig08_learning_cycle",
                "Fig. 8 — learning cycle: L3b VLM time per decision, running consistency and the "
                "promotion threshold" + _bin_note(res.learning),
                opts,
            )
        )
    if res.transfer:
        done.append(
            save(
                resolve_figure(a, res.transfer),
                out_dir,
                "fig09_resolve_times",
                "Fig. 9 — L3a resolve time per scenario on the transfer robot"
                + _points_note(x.resolve_ms.n for x in res.transfer.rows if x.scenario is not None),
                opts,
            )
        )
    if res.latency:
        done.append(
            save(
                latency_figure(a, res.latency),
                out_dir,
                "fig10_latency",
                "Fig. 10 — L3b VLM versus L3a M3 time (log scale) and statistics"
                + _points_note((res.latency.l3b.stats.n, res.latency.l3a.stats.n)),
                opts,
            )
        )
    if res.transfer:
        done.append(
            save(
                outcome_figure(res.transfer),
                out_dir,
                "fig11_navigation_outcomes",
                "Fig. 11 — navigation outcome per scenario on the transfer robot",
                opts,
            )
        )
    if sens is not None:
        done.append(
            save(
                sensitivity_figure(sens),
                out_dir,
                "fig_sensitivity",
                "Sensitivity — fast-path rate against the Step-0 threshold and the promotion "
                "criteria (Δ: decisions resolving to another node than logged)",
                opts,
            )
        )
    return tuple(done)
