"""The paper's printed numbers (paper.json) set against the same quantities computed from the logs.

Each check names where the paper states the number, what the logs give, whether the two agree
at the printed precision, and — where they differ or agree only under one convention — why.
The logs win: every number the report prints comes from them; this list records the gaps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import orjson
import polars as pl

from sasctl.extract.frame import collect_one
from sasctl.stats import tables as t
from sasctl.stats.data import LOG_KEY, aggregate, count, sample
from sasctl.stats.results import Results
from sasctl.stats.tests import cohen_d, mann_whitney

AGREES = "agrees"
LISTED_OUT = 20  # values a check lists before it says how many more there are
DIFFERS = "differs"


@dataclass(frozen=True, slots=True)
class Check:
    """One paper-versus-logs comparison."""

    id: str
    where: str
    quantity: str
    paper: str
    logs: str
    status: str
    explanation: str


@cache
def paper_values() -> dict[str, Any]:
    """The paper's printed numbers (package data `paper.json`)."""
    doc: dict[str, Any] = orjson.loads(
        resources.files("sasctl.stats").joinpath("paper.json").read_bytes()
    )
    return doc


def same(printed: str, value: float | None) -> bool:
    """True when `value` rounds to the printed number (decimals, or significant digits if e)."""
    if value is None or math.isnan(value):
        return False
    if "e" in printed:
        mantissa, exp = printed.split("e")
        digits = len(mantissa.replace("-", "").replace(".", "")) - 1
        scaled = value / 10 ** int(exp)
        return bool(round(scaled, digits) == float(mantissa))
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return bool(round(value, decimals) == float(printed))


def _status(ok: bool) -> str:
    return AGREES if ok else DIFFERS


def _f(v: float, d: int = 3) -> str:
    return f"{v:,.{d}f}"


Checker = Callable[[Results, dict[str, Any]], Iterator[Check]]
CHECKS: list[Checker] = []


def check(fn: Checker) -> Checker:
    """Register a checker (run in definition order)."""
    CHECKS.append(fn)
    return fn


@check
def _table10(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    le = r.learning
    if le is None:
        return
    v = p["table10"]
    times = [row.vlm_ms for row in le.rows]
    ok_times = len(times) == len(v["times"]) and all(
        same(pt, lt) for pt, lt in zip(v["times"], times, strict=True)
    )
    yield Check(
        "table10_times",
        v["where"],
        "the seven L3b VLM times and their target nodes",
        ", ".join(v["times"]) + f"; nodes {v['nodes']}",
        ", ".join(_f(x or 0, 0) for x in times) + f"; nodes {[row.node_id for row in le.rows]}",
        _status(ok_times and [row.node_id for row in le.rows] == v["nodes"]),
        f"these are the {len(times)} decisions of {le.selection.describe()}, in log order "
        f"({', '.join(sorted({row.file.rsplit('/', 1)[-1] for row in le.rows}))}).",
    )
    s = le.vlm_ms
    yield Check(
        "table10_sd",
        v["where"],
        "SD of the seven VLM times",
        f"{v['mean']} ± {v['sd']}",
        f"{_f(s.mean, 0)} ± {_f(s.sd_population, 0)} (population, ÷n); "
        f"± {_f(s.sd, 0)} (sample, ÷n−1)",
        _status(same(v["mean"], s.mean) and same(v["sd"], s.sd_population)),
        "Table 10 and §7.1 print the population SD (divide by n); Fig. 10 prints the sample SD "
        f"(divide by n−1) of the same {s.n} times: {_f(s.sd_population, 1)} vs {_f(s.sd, 1)}. "
        "sasctl reports both and uses the sample SD elsewhere.",
    )
    yield Check(
        "table10_consistency",
        v["where"],
        "correct decisions and consistency",
        f"{v['correct']}/{v['n']} = {v['consistency']}",
        f"{le.correct}/{le.n} = {le.consistency:.2f}",
        _status(le.correct == v["correct"] and same(v["consistency"], le.consistency)),
        "",
    )
    versions = dict(le.version_counts)
    claimed = p["s3new_version"]["navigator_version"]
    on_claimed = versions.get(claimed, 0)
    yield Check(
        "s3new_version",
        p["s3new_version"]["where"],
        "navigator version of the reported S3new VLM decisions",
        f"all S3new results use the corrected {claimed}",
        ", ".join(f"{x}×{k}" for x, k in le.version_counts),
        _status(on_claimed == le.n),
        f"the startup record governing each of the {le.n} decisions names the navigator "
        f"version; {le.n - on_claimed} of them ran under a start that logged a version "
        f"other than {claimed}, and no S3new L3b decision of this selection ran under {claimed}. "
        "Table 10's seven times are therefore the pre-correction (v4.7.4-start) records; the "
        "paper's statement that only post-fix data are reported does not hold for them.",
    )
    freq = p["s3new_frequency"]["frequency"]
    yield Check(
        "s3new_frequency",
        p["s3new_frequency"]["where"],
        "frequency of the S3new instruction when it was promoted",
        str(freq),
        f"{le.n} decisions in {le.selection.session or 'the selected logs'}",
        _status(le.n == freq),
        "the paper counts one more, from a pre-experimental session that is not in the public "
        "logs; the logs alone still meet the §5.2 criteria "
        f"(frequency {le.promotion.frequency}, consistency {le.promotion.consistency:.2f}).",
    )


@check
def _latency(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    lat = r.latency
    if lat is None:
        return
    v = p["fig10"]
    for side, g in (("l3b", lat.l3b), ("l3a", lat.l3a)):
        pv, s = v[side], g.stats
        ok = (
            s.n == pv["n"]
            and same(pv["mean"], s.mean)
            and same(pv["sd"], s.sd)
            and same(pv["min"], s.min)
            and same(pv["max"], s.max)
        )
        d = 0 if side == "l3b" else 3
        yield Check(
            f"fig10_{side}",
            v["where"],
            f"{g.label}: n, mean, SD, min, max",
            f"{pv['n']}, {pv['mean']}, {pv['sd']}, {pv['min']}, {pv['max']}",
            f"{s.n}, {_f(s.mean, d)}, {_f(s.sd, d)}, {_f(s.min, d)}, {_f(s.max, d)}",
            _status(ok),
            "SD here is the sample SD (÷n−1).",
        )
    yield Check(
        "fig10_speedup",
        v["where"],
        "speedup (ratio of the mean times)",
        f"{v['speedup']}×",
        f"{_f(lat.speedup, 0)}×",
        _status(same(v["speedup"], lat.speedup)),
        "the abstract's '103,000×' is this ratio rounded.",
    )


@check
def _table8(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    v = p["table8"]
    f = r.funnel
    per = {row.label: dict(zip(f.sessions, row.counts, strict=True)) for row in f.rows}
    for session, counts in v["counts"].items():
        if session not in f.sessions:
            continue
        if "total" in counts:
            logged = next(row for row in f.rows if row.row_type == "scenario_subtotal")
            n = dict(zip(f.sessions, logged.counts, strict=True))[session]
            yield Check(
                f"table8_{session}",
                v["where"],
                f"{session} scenario decisions",
                str(counts["total"]),
                str(n),
                _status(n == counts["total"]),
                "",
            )
            continue
        logged_counts = {sid: per.get(sid, {}).get(session, 0) for sid in counts}
        diff = [sid for sid in counts if counts[sid] != logged_counts[sid]]
        yield Check(
            f"table8_{session}",
            v["where"],
            f"{session} decisions per scenario",
            ", ".join(f"{k}({n})" for k, n in counts.items()),
            ", ".join(f"{k}({logged_counts[k]})" for k in counts),
            _status(not diff),
            (
                f"{', '.join(diff)} differ; the totals are {sum(counts.values())} (paper) and "
                f"{sum(logged_counts.values())} (logs). The logs and the authors' own "
                "docs/ac_inclusion_funnel.csv agree with each other, so Table 8 miscounts one "
                "decision between these scenarios."
                if diff
                else ""
            ),
        )


@check
def _fastpath(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    v = p["fast_path"]
    d = r.analysis.decisions
    is_l3b = pl.col("resolution_method") == t.L3B
    per = collect_one(
        d.group_by("scenario", is_l3b.fill_null(False).alias("l3b")).agg(
            n=pl.len(), fast=pl.col("fast_path").sum()
        )
    )
    inside = per.filter(pl.col("scenario").is_not_null())
    sub_n, fast = int(inside["n"].sum()), int(inside["fast"].sum())
    l3b_in = inside.filter(pl.col("l3b"))
    by_scn = l3b_in.select("scenario", "n").sort("scenario")
    l3b_sub = int(l3b_in["n"].sum())
    l3b_all = int(per.filter(pl.col("l3b"))["n"].sum())
    rows = {(x.population, x.session): x for x in r.fastpath.rows}
    first = r.analysis.sessions[0] if r.analysis.sessions else ""
    a_all = rows.get(("all records", first))
    outside = d.filter(pl.col("scenario").is_null() & is_l3b)
    said = collect_one(outside.select(pl.col("instruction").unique()))["instruction"]
    yield Check(
        "fast_path",
        v["where"],
        "L3a (fast-path) share of the scenario decisions",
        f"{v['fast']}/{v['n']} (88%), {v['l3b']} L3b, all {'/'.join(v['l3b_scenarios'])}",
        (
            f"{fast}/{sub_n} ({fast / sub_n:.1%}), {l3b_sub} L3b: "
            + ", ".join(f"{s} {n}" for s, n in by_scn.iter_rows())
        )
        if sub_n
        else "no scenario decisions",
        _status(fast == v["fast"] and sub_n == v["n"]),
        f"the paper's 10 L3b decisions are all {l3b_all} L3b records of the "
        f"{r.analysis.height} logged, including {l3b_all - l3b_sub} outside the scenario subset "
        f"({', '.join(sorted(set(said.to_list())))}); the subset holds "
        f"{l3b_sub}. The 88% figure is {first}'s all-records rate "
        + (f"{a_all.fast}/{a_all.n} = {a_all.rate:.1%}" if a_all else "")
        + f" (SESSIONS.md), not a rate over the {sub_n}.",
    )
    b = r.xfer
    if b.platform and b.session:
        on_b = d.filter(
            (pl.col("session_group") == b.session) & (pl.col("platform_id") == b.platform)
        )
        got = aggregate(on_b, n=pl.len(), fast=pl.col("fast_path").sum())
        k_fast, on_b_n = int(got["fast"] or 0), int(got["n"])
        rate = k_fast / on_b_n if on_b_n else 0.0
        yield Check(
            "session_b_l3a",
            p["session_b_l3a"]["where"],
            f"L3a share of every {b.platform} decision in {b.session}",
            "100%",
            f"{k_fast}/{on_b_n} ({rate:.0%})",
            _status(rate == p["session_b_l3a"]["rate"]),
            "",
        )


@check
def _accuracy(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    d = r.analysis.decisions.filter(pl.col("scenario").is_not_null())
    got = aggregate(d, n=pl.len(), ok=t.CORRECT_N)
    n, ok = int(got["n"]), int(got["ok"])
    wrong = d.filter(~pl.col("correct").fill_null(False))
    keys = ["scenario", "session_id", "navigator_version", "resolution_method", "node_id"]
    # In order of first appearance in log order, as a group-by keeping order lists them.
    grouped = (
        collect_one(
            wrong.group_by([*keys, "expected_node", "m3_preferences_count"]).agg(
                len=pl.len(), _first=LOG_KEY.min()
            )
        )
        .sort("_first", nulls_last=True)
        .iter_rows(named=True)
    )
    detail = "; ".join(
        f"{x['scenario']} ×{x['len']} in {x['session_id']} ({x['navigator_version']}, "
        f"{x['resolution_method']}): node {x['node_id']}, expected {x['expected_node']}"
        + (
            " — its start loaded a digest with 0 M3 preferences, so Step 0 had nothing to match"
            if x["m3_preferences_count"] == 0
            else ""
        )
        for x in grouped
    )
    yield Check(
        "semantic_accuracy",
        p["semantic_accuracy"]["where"],
        "semantic resolution accuracy over every scenario decision",
        "100%",
        f"{ok}/{n} ({ok / n:.1%})" if n else "no scenario decisions",
        _status(n > 0 and ok == n),
        (
            "100% holds on the transfer robot (Table 11); over all sessions the incorrect "
            f"targets are: {detail}."
            if detail
            else ""
        ),
    )
    s5 = d.filter(pl.col("scenario") == "S5")
    want = p["s5_node"]["node"]
    per = collect_one(
        s5.group_by("platform_id", "navigator_version", "node_id")
        .len()
        .sort("platform_id", "navigator_version", "node_id")
    )
    s5_n = int(per["len"].sum())
    yield Check(
        "s5_node",
        p["s5_node"]["where"],
        "S5 ('closest plant') target on both robots",
        f"node {want} on both",
        "; ".join(f"{pl_} {ver}: node {n}×{k}" for pl_, ver, n, k in per.iter_rows()),
        _status(bool(s5_n) and bool(per.filter(pl.col("node_id") != want).height == 0)),
        _s5_why(r, s5, s5_n),
    )


def _s5_why(r: Results, s5: pl.LazyFrame, n: int) -> str:
    scenario = r.analysis.scenarios.get("S5")
    cls = scenario.expected_nearest_class
    hosts = {q.nearest_node_id for q in r.analysis.env.pois if q.class_name == cls}
    stray = collect_one(
        s5.filter(~pl.col("node_id").is_in(sorted(hosts)))
        .group_by("navigator_version", "node_id")
        .len()
    )
    wrong = count(s5.filter(~pl.col("correct").fill_null(False)))
    why = (
        f"the correct target is the {cls} nearest the logged start pose, so it need not be the "
        f"same node on every run; {wrong} of {n} decisions missed it"
    )
    if stray.height:
        vers = ", ".join(sorted(set(map(str, stray["navigator_version"].to_list()))))
        nodes = sorted(set(stray["node_id"].to_list()))
        why += (
            f"; {int(stray['len'].sum())} (navigator {vers}) went to node(s) {nodes}, which host "
            f"no {cls} "
            "— the pre-correction YOLO detections of §7.1"
        )
    return why + "."


@check
def _s4(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    v = p["s4_counts"]
    d = r.analysis.decisions.filter(pl.col("scenario") == "S4")
    got = {}
    for platform in v["counts"]:
        g = d.filter(pl.col("platform_id") == platform)
        # The paper's per-robot counts come from each robot's own session, not from session C.
        sess = r.xfer.session if platform == r.xfer.platform else r.learn.session
        g = g.filter(pl.col("session_group") == sess) if sess else g
        k = aggregate(g, n=pl.len(), ok=t.CORRECT_N)
        got[platform] = (int(k["n"]), int(k["ok"]))
    b = r.transfer
    s4_b = next((row for row in b.rows if row.scenario == "S4"), None) if b else None
    yield Check(
        "s4_counts",
        v["where"],
        "S4 ('go to lab_cb204') correct per robot and mean resolve ms on B",
        ", ".join(f"{k} {n}/{n}" for k, n in v["counts"].items()) + f"; {v['mean_b']} ms",
        ", ".join(f"{k} {c}/{n}" for k, (n, c) in got.items())
        + (f"; {_f(s4_b.resolve_ms.mean)} ms" if s4_b else ""),
        _status(
            all(got[k] == (n, n) for k, n in v["counts"].items())
            and s4_b is not None
            and same(v["mean_b"], s4_b.resolve_ms.mean)
        ),
        "",
    )


@check
def _table11(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    tr = r.transfer
    if tr is None:
        return
    v = p["table11"]
    for row in tr.rows:
        key = row.scenario or row.category
        pv = v["rows"].get(key)
        if pv is None:
            continue
        s = row.resolve_ms
        parts_ok = [row.n == pv["n"], row.nav_success == pv["nav"]]
        paper = f"N {pv['n']}, nav {pv['nav']}/{pv['n']}"
        logs = f"N {row.n}, nav {row.nav_success}/{row.n}"
        why = ""
        if "mean" in pv:
            sd_s, sd_p = same(pv["sd"], s.sd), same(pv["sd"], s.sd_population)
            parts_ok += [same(pv["mean"], s.mean), sd_s or sd_p]
            paper += f", {pv['mean']} ± {pv['sd']} ms"
            logs += f", {_f(s.mean)} ± {_f(s.sd)} (sample) / {_f(s.sd_population)} (population)"
            if sd_s and sd_p:
                why = "both SD conventions round to the printed SD."
            elif sd_s:
                why = "the printed SD is the sample SD (÷n−1)."
            elif sd_p:
                why = "the printed SD is the population SD (÷n)."
            else:
                why = (
                    f"no SD convention gives {pv['sd']}: the logs give {_f(s.sd, 4)} (sample) and "
                    f"{_f(s.sd_population, 4)} (population); the mean agrees, so the printed SD "
                    "is not reproducible from the published resolve times."
                )
        yield Check(
            f"table11_{key.replace(' ', '_')}",
            v["where"],
            f"{key}: N, resolve ms, navigation success",
            paper,
            logs,
            _status(all(parts_ok)),
            why,
        )
    xy = p["xy_error"]
    if tr.xy_missed and tr.xy_complete:
        m, c = tr.xy_missed, tr.xy_complete
        yield Check(
            "xy_error",
            xy["where"],
            "mean XY error of missed vs completed runs",
            f"{xy['missed']} m vs {xy['complete']} m",
            f"mean {_f(m.mean, 2)} m (median {_f(m.median, 2)} m, n={m.n}) vs mean "
            f"{_f(c.mean, 2)} m (median {_f(c.median, 2)} m)",
            _status(same(xy["missed"], m.mean) and same(xy["complete"], c.mean)),
            (
                f"the printed {xy['missed']} m is the median of the {m.n} missed runs "
                f"({_f(m.median, 3)} m), not their mean."
                if same(xy["missed"], m.median) and not same(xy["missed"], m.mean)
                else ""
            ),
        )


@check
def _s2(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    b = r.xfer
    v = p["s2_confirmation"]
    d = r.analysis.decisions.filter(pl.col("scenario") == "S2")
    d = t.replace_subset(b).apply(d)
    got = aggregate(
        d,
        n=pl.len(),
        unconfirmed=(pl.col("confirmed") == False).sum(),  # noqa: E712 - polars
    )
    n = int(got["n"])
    if not n:
        return
    unconfirmed = int(got["unconfirmed"])
    xy = sample(d, "xy_error_m")
    mean = sum(xy) / len(xy)
    sd = math.sqrt(sum((x - mean) ** 2 for x in xy) / (len(xy) - 1)) if len(xy) > 1 else 0.0
    yield Check(
        "s2_confirmation",
        v["where"],
        "S2 (fire) visual confirmation and XY error",
        f"confirmed=false {v['unconfirmed']}/{v['n']}, XY {v['xy_mean']} ± {v['xy_sd']} m",
        f"confirmed=false {unconfirmed}/{n}, XY {_f(mean, 2)} ± {_f(sd, 2)} m",
        _status(
            unconfirmed == v["unconfirmed"]
            and n == v["n"]
            and same(v["xy_mean"], mean)
            and same(v["xy_sd"], sd)
        ),
        "",
    )


@check
def _tests(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    pt, lat = r.tests, r.latency
    if pt is None:
        return
    v = p["tests"]
    if pt.cp:
        c = pt.cp
        yield Check(
            "clopper_pearson",
            v["where"],
            "M3 transfer accuracy, Clopper–Pearson 95% CI",
            f"{v['cp']['k']}/{v['cp']['n']}, [{v['cp']['low']}, {v['cp']['high']}]",
            f"{c.k}/{c.n}, [{c.low:.3f}, {c.high:.3f}]",
            _status(
                (c.k, c.n) == (v["cp"]["k"], v["cp"]["n"])
                and same(v["cp"]["low"], c.low)
                and same(v["cp"]["high"], c.high)
            ),
            "",
        )
    if pt.mwu and lat is not None:
        m = pt.mwu
        vlm = _vlm_times(r)
        m3 = _m3_times(r)
        exact = mann_whitney(vlm, m3, "greater", "exact")
        no_cc = mann_whitney(vlm, m3, "greater", "asymptotic", continuity=False)
        yield Check(
            "mann_whitney",
            v["where"],
            "Mann–Whitney U, L3b vs L3a M3 (one-sided)",
            f"U = {v['mwu']['u']}, p = {v['mwu']['p']}",
            f"U = {m.u:.0f}, p = {m.p:.3g}",
            _status(same(v["mwu"]["u"], m.u) and same(v["mwu"]["p"], m.p)),
            "p ≈ 2.12e-5 is the asymptotic normal approximation WITH continuity correction "
            f"(tie-corrected); without it p = {no_cc.p:.3g}; the exact distribution gives "
            f"p = {exact.p:.3g} (= 1/C({m.n_x + m.n_y},{m.n_x}) at complete separation, "
            f"U = {m.n_x}·{m.n_y}).",
        )
    if pt.d:
        vlm = _vlm_times(r)
        m3 = _m3_times(r)
        alt = {c: cohen_d(vlm, m3, c).d for c in ("pooled_population", "average_variance")}
        yield Check(
            "cohen_d",
            v["where"],
            "Cohen's d, L3b vs L3a M3",
            f"d = {v['d']}",
            f"d = {pt.d.d:.2f}",
            _status(same(v["d"], pt.d.d)),
            "7.30 is the difference of means over the pooled SD with n−1 weights, "
            "sqrt(((n1−1)s1² + (n2−1)s2²)/(n1+n2−2)); pooling with n weights gives "
            f"{alt['pooled_population']:.2f}, the root mean of the two variances "
            f"{alt['average_variance']:.2f}.",
        )
    for key, sw in (("sw_m3", pt.sw_m3), ("sw_det", pt.sw_det), ("sw_vlm", pt.sw_vlm)):
        if sw is None:
            continue
        pv = v[key]
        yield Check(
            f"shapiro_{key[3:]}",
            v["where"],
            f"Shapiro–Wilk ({key[3:]}, n={sw.n})",
            f"W = {pv['w']}, p = {pv['p']}",
            f"W = {sw.w:.3f}, p = {sw.p:.3f}",
            _status(same(pv["w"], sw.w) and same(pv["p"], sw.p)),
            "",
        )
    if pt.fisher:
        yield Check(
            "fisher",
            v["where"],
            "Fisher's exact, M3 vs deterministic navigation success (two-sided)",
            f"p = {v['fisher']}",
            f"p = {pt.fisher.p:.3f}, table {pt.fisher.table}",
            _status(same(v["fisher"], pt.fisher.p)),
            "",
        )
    if pt.mwu_det:
        m = pt.mwu_det
        vd = v["mwu_det"]
        yield Check(
            "mann_whitney_det",
            v["where"],
            "Mann–Whitney U, deterministic vs M3 resolve time (one-sided)",
            f"U = {vd['u']}, p < {vd['p_below']}",
            f"U = {m.u:.0f}, p = {m.p:.3g} (asymptotic, continuity-corrected)",
            _status(same(vd["u"], m.u) and m.p < vd["p_below"]),
            "",
        )


def _m3_times(r: Results) -> Sequence[float]:
    lat = r.latency
    if lat is None:
        return []
    return sample(lat.l3a.selection.apply(r.analysis.decisions), "resolve_ms")


def _vlm_times(r: Results) -> Sequence[float]:
    le = r.learning
    return sample(le.selection.apply(r.analysis.decisions), "vlm_ms") if le else []


@check
def _concurrent(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    c = r.concurrent
    if c is None:
        return
    v = p["concurrent"]
    got = {pair.label: {h.platform: h.node_id for h in pair.decisions} for pair in c.pairs}
    all_ok = c.all_complete
    one = len(c.digests) == 1 and c.digests[0].startswith(v["digest_prefix"])
    yield Check(
        "concurrent",
        v["where"],
        "concurrent pairs: nodes per robot, outcome, shared digest",
        f"{v['pairs']}, all mission_complete, digest {v['digest_prefix']}",
        f"{got}, all correct and complete: {all_ok}, digests "
        f"{[d[:8] for d in c.digests]}, one platform per file: {c.single_platform_files}",
        _status(got == v["pairs"] and all_ok and one and c.single_platform_files),
        "",
    )


@check
def _claims(r: Results, p: dict[str, Any]) -> Iterator[Check]:
    """The abstract's and §9's summary claims, recomputed from the same logs as the tables."""
    d = r.analysis.decisions
    v = p["sub_ms"]
    sub = d.filter(pl.col("scenario").is_not_null())
    fast_path = pl.col("fast_path").fill_null(False)
    quick_ = fast_path & (pl.col("resolve_ms").fill_null(float("inf")) < v["bound_ms"])
    got = aggregate(sub, n=pl.len(), fast=fast_path.sum(), quick=quick_.sum())
    sub_n, fast_n, quick = int(got["n"]), int(got["fast"]), int(got["quick"])
    yield Check(
        "sub_0_1_ms",
        v["where"],
        f"share of the {sub_n} scenario decisions resolved by L3a in under {v['bound_ms']} ms",
        v["share"],
        f"{quick}/{sub_n} ({quick / sub_n:.0%}) under {v['bound_ms']} ms; {fast_n} L3a in all"
        if sub_n
        else "no scenario decisions",
        _status(bool(sub_n) and round(100 * quick / sub_n) == int(v["share"].rstrip("%"))),
        f"{fast_n - quick} L3a resolutions took {v['bound_ms']} ms or more (Step 6 "
        "proximity and the deterministic steps; Table 11's S5 mean is 0.400 ms): 'under 0.1 ms' "
        "holds for the M3 fast path, not for 88% of the decisions.",
    )
    lat, tr = r.latency, r.transfer
    if lat is None:
        return
    c2 = p["c2_exceeding"]
    yield Check(
        "c2_exceeding",
        c2["where"],
        "speedup, as 'exceeding' a bound",
        f"> {c2['speedup']:,}×",
        f"{_f(lat.speedup, 0)}×",
        _status(lat.speedup > c2["speedup"]),
        f"the measured ratio {lat.l3b.stats.mean:,.1f} / {lat.l3a.stats.mean:.4f} ms is just "
        f"below {c2['speedup']:,}×; 'approximately 103,000×' (§7.2) is right, 'exceeding' is not.",
    )
    s3 = next((x for x in tr.rows if x.scenario == "S3new"), None) if tr else None
    v = p["c2_s3new"]
    if s3 is not None:
        ratio = lat.l3b.stats.mean / s3.resolve_ms.mean
        yield Check(
            "c2_s3new_speedup",
            v["where"],
            "speedup implied by the S3new transfer mean",
            f"{v['mean_ms']} ms, {int(v['speedup']):,}×",
            f"{s3.resolve_ms.mean:.3f} ms, {_f(ratio, 0)}×",
            _status(same(v["mean_ms"], s3.resolve_ms.mean) and same(v["speedup"], ratio)),
            f"{int(v['speedup']):,}× is the ratio to the mean of all {lat.l3a.stats.n} M3 "
            f"resolutions ({lat.l3a.stats.mean:.3f} ms); against the S3new mean the sentence "
            f"quotes, the ratio is {_f(ratio, 0)}×.",
        )
    v = p["l3b_range"]
    ms = pl.col("vlm_ms")
    l3b = d.filter((pl.col("resolution_method") == t.L3B) & ms.is_not_null())
    inside = ms.is_between(v["low_s"] * 1000, v["high_s"] * 1000)
    got = aggregate(l3b, n=pl.len(), lo=ms.min(), hi=ms.max(), out=(~inside).sum())
    n_vlm, n_out = int(got["n"]), int(got["out"] or 0)
    if n_vlm:
        # The calls outside, smallest first: all of them up to LISTED_OUT, then "… N more".
        shown = collect_one(l3b.filter(~inside).select(ms.sort().head(LISTED_OUT)))["vlm_ms"]
        more = f", … {n_out - shown.len():,} more" if n_out > shown.len() else ""
        yield Check(
            "l3b_2_9_s",
            v["where"],
            f"L3b inference time of the {n_vlm} L3b decisions in the logs",
            f"{v['low_s']}–{v['high_s']} s per decision",
            f"{got['lo'] / 1000:.1f}–{got['hi'] / 1000:.1f} s",
            _status(not n_out),
            (
                f"{n_out} of {n_vlm} L3b calls fall outside: "
                + ", ".join(f"{x / 1000:.1f} s" for x in shown.to_list())
                + more
                + "."
            )
            if n_out
            else "",
        )


def discrepancies(r: Results) -> tuple[Check, ...]:
    """Every check, in the paper's order of presentation."""
    p = paper_values()
    return tuple(c for fn in CHECKS for c in fn(r, p))
