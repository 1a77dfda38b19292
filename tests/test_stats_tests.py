"""The statistics wrappers against closed-form values computed independently here."""

from __future__ import annotations

import math

import pytest

from sasctl.stats.tests import (
    InsufficientData,
    clopper_pearson,
    cohen_d,
    describe,
    fisher_exact,
    mann_whitney,
    shapiro_wilk,
)


def test_clopper_pearson_all_successes_has_the_closed_form_lower_bound() -> None:
    # For k = n the exact lower bound solves p^n = alpha/2.
    r = clopper_pearson(33, 33)
    assert r.high == 1.0
    assert r.low == pytest.approx(0.025 ** (1 / 33), abs=1e-12)
    assert (r.k, r.n, r.proportion, r.confidence) == (33, 33, 1.0, 0.95)


def test_clopper_pearson_no_successes() -> None:
    r = clopper_pearson(0, 10)
    assert r.low == 0.0
    assert r.high == pytest.approx(1 - 0.025 ** (1 / 10), abs=1e-12)


def test_clopper_pearson_interior_brackets_the_proportion() -> None:
    r = clopper_pearson(6, 7)
    assert r.low < 6 / 7 < r.high
    # Known value (beta quantiles): [0.4213, 0.9964].
    assert (round(r.low, 4), round(r.high, 4)) == (0.4213, 0.9964)


@pytest.mark.parametrize(("k", "n"), [(1, 0), (-1, 3), (4, 3)])
def test_clopper_pearson_rejects_impossible_counts(k: int, n: int) -> None:
    with pytest.raises(InsufficientData):
        clopper_pearson(k, n)


def test_mann_whitney_exact_p_at_complete_separation_is_one_over_binomial() -> None:
    x = [10.0, 11.0, 12.0]
    y = [1.0, 2.0, 3.0, 4.0]
    r = mann_whitney(x, y, "greater", "exact")
    assert r.u == r.u_max == 12
    assert r.p == pytest.approx(1 / math.comb(7, 3))
    assert not r.continuity


def test_mann_whitney_asymptotic_with_continuity_matches_the_normal_formula() -> None:
    x = [float(v) for v in range(100, 107)]
    y = [float(v) for v in range(33)]
    r = mann_whitney(x, y, "greater", "asymptotic", continuity=True)
    n1, n2 = 7, 33
    z = (r.u - n1 * n2 / 2 - 0.5) / math.sqrt(n1 * n2 * (n1 + n2 + 1) / 12)
    assert r.u == 231
    assert r.p == pytest.approx(0.5 * math.erfc(z / math.sqrt(2)), rel=1e-9)
    without = mann_whitney(x, y, "greater", "asymptotic", continuity=False)
    assert without.p < r.p


def test_cohen_d_conventions() -> None:
    x = [1.0, 2.0, 3.0, 4.0]
    y = [2.0, 4.0, 6.0]
    mx, my = 2.5, 4.0
    vx, vy = 5 / 3, 4.0  # sample variances
    pooled = math.sqrt((3 * vx + 2 * vy) / 5)
    assert cohen_d(x, y).d == pytest.approx((mx - my) / pooled)
    assert cohen_d(x, y, "average_variance").d == pytest.approx(
        (mx - my) / math.sqrt((vx + vy) / 2)
    )
    pop = math.sqrt((4 * 1.25 + 3 * (8 / 3)) / 7)
    assert cohen_d(x, y, "pooled_population").d == pytest.approx((mx - my) / pop)
    assert cohen_d(x, y).convention == "pooled_sample"


def test_shapiro_wilk_bounds_and_minimum_size() -> None:
    r = shapiro_wilk([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0])
    assert 0.9 < r.w <= 1.0 and r.p > 0.5 and r.n == 8
    skewed = shapiro_wilk([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 50.0])
    assert skewed.p < 0.001
    with pytest.raises(InsufficientData, match="at least 3"):
        shapiro_wilk([1.0, 2.0])


def _fisher_two_sided(a: int, b: int, c: int, d: int) -> float:
    # Sum of hypergeometric probabilities no larger than the observed table's.
    r1, c1, n = a + b, a + c, a + b + c + d

    def prob(x: int) -> float:
        return math.comb(c1, x) * math.comb(n - c1, r1 - x) / math.comb(n, r1)

    obs = prob(a)
    lo, hi = max(0, r1 + c1 - n), min(r1, c1)
    return sum(prob(x) for x in range(lo, hi + 1) if prob(x) <= obs * (1 + 1e-7))


def test_fisher_exact_matches_the_hypergeometric_sum() -> None:
    r = fisher_exact(((28, 5), (8, 0)))
    assert r.p == pytest.approx(_fisher_two_sided(28, 5, 8, 0))
    assert r.alternative == "two-sided"
    with pytest.raises(InsufficientData):
        fisher_exact(((0, 0), (0, 0)))


def test_describe_gives_both_standard_deviations() -> None:
    s = describe([2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0])
    assert s.sd_population == pytest.approx(2.0)
    assert s.sd == pytest.approx(math.sqrt(32 / 7))
    assert (s.n, s.mean, s.median, s.min, s.max) == (8, 5.0, 4.5, 2.0, 9.0)
    assert math.isnan(describe([3.0]).sd)


def test_exact_mann_whitney_matches_scipy_without_ties_and_counts_ties_exactly() -> None:
    import itertools
    import math

    from scipy import stats as st

    from sasctl.stats.tests import mann_whitney_exact

    x, y = [0.3, 1.7, 2.2, 5.1, 0.9], [0.1, 0.4, 1.1, 3.3, 0.2, 2.9]
    for alt in ("greater", "less", "two-sided"):
        ours = mann_whitney_exact(x, y, alt)  # type: ignore[arg-type]
        theirs = st.mannwhitneyu(x, y, alternative=alt, method="exact")
        assert ours.statistic == theirs.statistic and math.isclose(ours.pvalue, theirs.pvalue)
    # With ties: the p is the share of all splits of the pooled values with U >= observed.
    tx, ty = [1.0, 2.0, 2.0, 4.0], [2.0, 0.5, 1.0, 3.0, 0.5]
    m = mann_whitney_exact(tx, ty, "greater")
    pooled = tx + ty

    def u_of(idx: tuple[int, ...]) -> float:
        a = [pooled[i] for i in idx]
        b = [pooled[i] for i in range(len(pooled)) if i not in idx]
        return sum((u > v) + 0.5 * (u == v) for u in a for v in b)

    splits = list(itertools.combinations(range(len(pooled)), len(tx)))
    brute = sum(u_of(s) >= m.statistic for s in splits) / len(splits)
    assert math.isclose(m.pvalue, brute) and m.method == "exact"


def test_effect_sizes_and_their_intervals() -> None:
    from sasctl.stats.tests import cohen_d, mann_whitney, rank_biserial

    m = mann_whitney([5.0, 6.0, 7.0], [1.0, 2.0, 3.0, 4.0])
    assert rank_biserial(m).statistic == 1.0  # complete separation
    assert rank_biserial(mann_whitney([1.0, 4.0], [2.0, 3.0])).statistic == 0.0
    d = cohen_d([1.0, 2.0, 3.0, 4.0, 5.0], [2.0, 3.0, 4.0, 5.0, 6.0])
    assert d.low is not None and d.high is not None and d.low < d.statistic < d.high
    # The bounds are where the noncentral t puts the observed t at the 97.5th / 2.5th percentile.
    import math

    from scipy import stats as st

    from sasctl.stats.tests import d_interval

    scale = math.sqrt(5 * 5 / 10)
    t_obs = d.statistic * scale
    assert math.isclose(st.nct.cdf(t_obs, 8, d.low * scale), 0.975, abs_tol=1e-8)
    assert math.isclose(st.nct.cdf(t_obs, 8, d.high * scale), 0.025, abs_tol=1e-8)
    low, high = d_interval(-d.statistic, 5, 5)
    assert math.isclose(low, -d.high) and math.isclose(high, -d.low)  # symmetric in the sign
