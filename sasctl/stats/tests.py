"""The statistics of §6.6, each returning a named result (after scipy.stats' result objects).

Every test result has `statistic` and `pvalue` (None where the test gives no p), as scipy's do,
plus the paper's own symbol for the statistic (`u`, `w`, `d`, `p`) as a read-only alias.

scipy and statsmodels do the arithmetic; these wrappers fix the conventions the paper leaves
implicit and record them in the result, so a table can say which one produced a number.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats as st
from scipy.optimize import brentq
from statsmodels.stats.proportion import proportion_confint

from sasctl.errors import EXIT_INVALID, SasctlError

Alternative = Literal["greater", "less", "two-sided"]
MwuMethod = Literal["asymptotic", "exact"]
SdConvention = Literal["pooled_sample", "pooled_population", "average_variance"]


class InsufficientData(SasctlError, ValueError):
    """A test cannot be computed on this many observations."""

    exit_code = EXIT_INVALID


def _array(values: Sequence[float], name: str, minimum: int) -> np.ndarray:
    arr: np.ndarray = np.asarray(values, dtype=float)  # a list, or a sample's array of doubles
    arr = arr[~np.isnan(arr)]
    if arr.size < minimum:
        raise InsufficientData(f"{name}: needs at least {minimum} values, got {arr.size}")
    return arr


@dataclass(frozen=True, slots=True)
class Describe:
    """n, mean, both standard deviations (sample ddof=1, population ddof=0), min, median, max."""

    n: int
    mean: float
    sd: float
    sd_population: float
    min: float
    median: float
    max: float


def describe(values: Sequence[float]) -> Describe:
    """Descriptive statistics; `sd` is the sample SD (n-1), `sd_population` divides by n."""
    a = _array(values, "describe", 1)
    sd = float(a.std(ddof=1)) if a.size > 1 else math.nan
    return Describe(
        int(a.size),
        float(a.mean()),
        sd,
        float(a.std(ddof=0)),
        float(a.min()),
        float(np.median(a)),
        float(a.max()),
    )


@dataclass(frozen=True, slots=True)
class ClopperPearson:
    """Exact binomial (Clopper–Pearson) interval for k successes in n trials."""

    k: int
    n: int
    proportion: float
    low: float
    high: float
    confidence: float = 0.95

    @property
    def statistic(self) -> float:
        """The observed proportion k/n."""
        return self.proportion

    @property
    def pvalue(self) -> None:
        """An interval, not a test: no p-value."""
        return None


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> ClopperPearson:
    """Clopper–Pearson exact interval (statsmodels `proportion_confint(method="beta")`)."""
    if n <= 0 or not 0 <= k <= n:
        raise InsufficientData(f"Clopper–Pearson: need 0 <= k <= n and n > 0, got {k}/{n}")
    low, high = proportion_confint(k, n, alpha=1 - confidence, method="beta")
    # statsmodels returns nan at the boundaries k=0 (low) and k=n (high); the exact bound is 0/1.
    low = 0.0 if k == 0 else float(low)
    high = 1.0 if k == n else float(high)
    return ClopperPearson(k, n, k / n, low, high, confidence)


@dataclass(frozen=True, slots=True)
class MannWhitney:
    """Mann–Whitney U of x against y; the statistic is U of x (scipy's convention)."""

    statistic: float
    pvalue: float
    alternative: str
    method: str
    continuity: bool
    n_x: int
    n_y: int

    @property
    def u(self) -> float:
        """U (the paper's symbol)."""
        return self.statistic

    @property
    def p(self) -> float:
        """The p-value."""
        return self.pvalue

    @property
    def u_max(self) -> int:
        """n_x·n_y: U equals this when every x exceeds every y (complete separation)."""
        return self.n_x * self.n_y

    @property
    def rank_biserial(self) -> float:
        """The Mann–Whitney effect size r = 2U/(n_x·n_y) − 1 (Kerby 2014): +1 when x > y always."""
        return 2 * self.statistic / self.u_max - 1


# The exact distribution is counted subset by subset (N·k·S integer additions): cheap up to a
# few dozen values, which is where the normal approximation is least trustworthy anyway.
EXACT_MAX_N = 60


def _rank_sum_counts(ranks2: Sequence[int], k: int) -> list[int]:
    """counts[s]: how many k-subsets of the (doubled) ranks sum to s."""
    total = sum(sorted(ranks2)[-k:]) if k else 0
    dp = [[0] * (total + 1) for _ in range(k + 1)]
    dp[0][0] = 1
    for i, r in enumerate(ranks2):
        for j in range(min(k, i + 1), 0, -1):
            prev, row = dp[j - 1], dp[j]
            for s_ in range(total, r - 1, -1):
                if prev[s_ - r]:
                    row[s_] += prev[s_ - r]
    return dp[k]


def mann_whitney_exact(
    x: Sequence[float], y: Sequence[float], alternative: Alternative = "greater"
) -> MannWhitney:
    """Mann–Whitney U with the exact permutation p: every split of the pooled values counted.

    Ties get midranks and the count is conditional on them, so the p is exact with ties too
    (no continuity correction, no normal approximation). Limited to EXACT_MAX_N values.
    """
    a = _array(x, "Mann–Whitney x", 1)
    b = _array(y, "Mann–Whitney y", 1)
    n = a.size + b.size
    if n > EXACT_MAX_N:
        raise InsufficientData(
            f"exact Mann–Whitney: n = {n} > {EXACT_MAX_N} (use the asymptotic p)"
        )
    ranks2 = [int(2 * float(r)) for r in st.rankdata(np.concatenate([a, b]))]  # midranks × 2
    k = int(a.size)
    counts = _rank_sum_counts(ranks2, k)
    observed = sum(ranks2[:k])
    u = observed / 2 - k * (k + 1) / 2
    ways = math.comb(n, k)
    greater = sum(counts[observed:]) / ways
    less = sum(counts[: observed + 1]) / ways
    pvalue = {"greater": greater, "less": less, "two-sided": min(1.0, 2 * min(greater, less))}[
        alternative
    ]
    return MannWhitney(u, pvalue, alternative, "exact", False, k, int(b.size))


def mann_whitney(
    x: Sequence[float],
    y: Sequence[float],
    alternative: Alternative = "greater",
    method: MwuMethod = "asymptotic",
    continuity: bool = True,
) -> MannWhitney:
    """Mann–Whitney U; asymptotic uses the normal approximation with tie correction."""
    a = _array(x, "Mann–Whitney x", 1)
    b = _array(y, "Mann–Whitney y", 1)
    r = st.mannwhitneyu(a, b, alternative=alternative, method=method, use_continuity=continuity)
    return MannWhitney(
        float(r.statistic),
        float(r.pvalue),
        alternative,
        method,
        continuity if method == "asymptotic" else False,
        int(a.size),
        int(b.size),
    )


@dataclass(frozen=True, slots=True)
class RankBiserial:
    """The rank-biserial correlation r = 2U/(n_x·n_y) − 1: Mann–Whitney's effect size."""

    statistic: float
    n_x: int
    n_y: int

    @property
    def pvalue(self) -> None:
        """An effect size, not a test: no p-value."""
        return None


def rank_biserial(m: MannWhitney) -> RankBiserial:
    """r of a Mann–Whitney result: +1 when every x exceeds every y, 0 for no effect."""
    return RankBiserial(m.rank_biserial, m.n_x, m.n_y)


@dataclass(frozen=True, slots=True)
class CohenD:
    """Cohen's d of x minus y over a standard deviation chosen by `convention`.

    `low`/`high`: the 95% confidence interval from the noncentral t distribution (the exact
    interval for d under normality with equal variances; Steiger & Fouladi 1997), or None when
    it cannot be computed (d infinite).
    """

    statistic: float
    mean_x: float
    mean_y: float
    sd: float
    convention: str
    low: float | None = None
    high: float | None = None
    confidence: float = 0.95

    @property
    def d(self) -> float:
        """d (the paper's symbol)."""
        return self.statistic

    @property
    def pvalue(self) -> None:
        """An effect size, not a test: no p-value."""
        return None


def cohen_d(
    x: Sequence[float], y: Sequence[float], convention: SdConvention = "pooled_sample"
) -> CohenD:
    """Cohen's d; `pooled_sample` is sqrt(((nx-1)sx² + (ny-1)sy²) / (nx+ny-2))."""
    a = _array(x, "Cohen's d x", 2)
    b = _array(y, "Cohen's d y", 2)
    nx, ny = a.size, b.size
    if convention == "pooled_sample":
        sd = math.sqrt(((nx - 1) * a.var(ddof=1) + (ny - 1) * b.var(ddof=1)) / (nx + ny - 2))
    elif convention == "pooled_population":
        sd = math.sqrt((nx * a.var(ddof=0) + ny * b.var(ddof=0)) / (nx + ny))
    else:
        sd = math.sqrt((a.var(ddof=1) + b.var(ddof=1)) / 2)
    mx, my = float(a.mean()), float(b.mean())
    d = (mx - my) / sd if sd > 0 else math.inf
    low, high = d_interval(d, nx, ny) if math.isfinite(d) else (None, None)
    return CohenD(d, mx, my, sd, convention, low, high)


def d_interval(d: float, nx: int, ny: int, confidence: float = 0.95) -> tuple[float, float]:
    """CI for Cohen's d by inverting the noncentral t: t = d·sqrt(nx·ny/(nx+ny)), df = nx+ny−2."""
    scale = math.sqrt(nx * ny / (nx + ny))
    t_obs, df = d * scale, nx + ny - 2
    tail = (1 - confidence) / 2

    def solve(target: float) -> float:
        # nct.cdf(t_obs; nc) falls as nc grows: bracket the root around t_obs, then bisect.
        f = lambda nc: float(st.nct.cdf(t_obs, df, nc)) - target  # noqa: E731
        width = 10.0 + abs(t_obs)
        return float(brentq(f, t_obs - width, t_obs + width, xtol=1e-10))

    return solve(1 - tail) / scale, solve(tail) / scale


@dataclass(frozen=True, slots=True)
class ShapiroWilk:
    """Shapiro–Wilk normality test."""

    statistic: float
    pvalue: float
    n: int

    @property
    def w(self) -> float:
        """W (the paper's symbol)."""
        return self.statistic

    @property
    def p(self) -> float:
        """The p-value."""
        return self.pvalue


# scipy's p for W is an approximation fitted up to this n; beyond, it warns (on stderr, once per
# call) and the Table 13 row says so in its method column instead.
SHAPIRO_P_MAX_N = 5000


def shapiro_wilk(values: Sequence[float]) -> ShapiroWilk:
    """Shapiro–Wilk W and p (scipy); needs at least 3 values (p approximate beyond 5,000)."""
    a = _array(values, "Shapiro–Wilk", 3)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "scipy.stats.shapiro: For N > 5000", UserWarning)
        r = st.shapiro(a)
    return ShapiroWilk(float(r.statistic), float(r.pvalue), int(a.size))


@dataclass(frozen=True, slots=True)
class FisherExact:
    """Fisher's exact test on a 2×2 table ((a, b), (c, d)): rows are groups, columns yes/no."""

    table: tuple[tuple[int, int], tuple[int, int]]
    statistic: float  # the odds ratio, as scipy reports it
    pvalue: float
    alternative: str = "two-sided"

    @property
    def odds_ratio(self) -> float:
        """The sample odds ratio (a·d)/(b·c)."""
        return self.statistic

    @property
    def p(self) -> float:
        """The p-value."""
        return self.pvalue


def fisher_exact(
    table: tuple[tuple[int, int], tuple[int, int]], alternative: Alternative = "two-sided"
) -> FisherExact:
    """Fisher's exact test (scipy), two-sided by default."""
    if sum(sum(r) for r in table) == 0:
        raise InsufficientData("Fisher's exact: the 2x2 table is empty")
    r = st.fisher_exact([list(table[0]), list(table[1])], alternative=alternative)
    return FisherExact(table, float(r.statistic), float(r.pvalue), alternative)
