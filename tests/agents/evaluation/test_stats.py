"""The evaluation statistics against closed forms and definitions.

IQM: the 25 % trimmed mean (Agarwal et al. 2021), checked on arrays whose middle half is
known and against scipy's independent ``trim_mean``. Probability of improvement: the
Mann-Whitney form, 1 for disjoint samples, 1/2 for identical ones (ties count half).
Bootstrap: the stratified resampling keeps each task's size, and the 95 % interval of
the IQM covers the known centre of a normal sample at the nominal rate.
"""

import numpy as np
import pytest
from scipy.stats import trim_mean

from agents.evaluation.stats import (
    iqm,
    iqm_ci,
    iqm_difference_ci,
    mann_whitney_poi,
    poi_ci,
    probability_of_improvement,
    retention_ci,
    stratified_bootstrap_indices,
)


def test_iqm_of_known_arrays():
    """1..8: floor(8/4) = 2 cut at each end, IQM = mean(3, 4, 5, 6) = 4.5 exactly; an
    outlier in the outer quarter does not move it; a constant array is its value."""
    assert iqm(np.arange(1, 9)) == 4.5
    assert iqm([1, 2, 3, 4, 5, 6, 7, 1e9]) == 4.5
    assert iqm(np.full((3, 4), 7.25)) == 7.25


def test_iqm_equals_scipy_trim_mean():
    """scipy.stats.trim_mean(x, 0.25) is an independent implementation of the same
    definition; sizes not divisible by 4 check the floor; float rounding only."""
    rng = np.random.default_rng(0)
    for n in (5, 9, 10, 11, 100, 203):
        x = rng.standard_normal(n)
        assert iqm(x) == pytest.approx(trim_mean(x, 0.25), rel=0, abs=1e-12)


def test_poi_disjoint_and_identical_samples():
    """P(X > Y) = 1 when every x exceeds every y, 0 the other way; identical samples
    give 1/2 (all ties count half, and the off-diagonal pairs split evenly)."""
    x = np.array([5.0, 6.0, 7.0])
    y = np.array([1.0, 2.0])
    assert mann_whitney_poi(x, y) == 1.0
    assert mann_whitney_poi(y, x) == 0.0
    assert mann_whitney_poi(x, x) == 0.5
    assert mann_whitney_poi([1.0, 1.0], [1.0]) == 0.5


def test_poi_equals_mann_whitney_u():
    """U / (n_x n_y) of scipy's Mann-Whitney test (ties half) is the same estimator."""
    from scipy.stats import mannwhitneyu

    rng = np.random.default_rng(1)
    x = rng.integers(0, 5, 30).astype(float)  # many ties
    y = rng.integers(0, 5, 20).astype(float)
    u = mannwhitneyu(x, y, alternative="two-sided").statistic
    assert mann_whitney_poi(x, y) == pytest.approx(u / (30 * 20), abs=1e-12)


def test_poi_per_unit_average():
    """Per unit, the Mann-Whitney PoI of the agent's runs against the baseline's; the
    mean over units. Unit 0: 2 of 2 runs above; unit 1: one above, one tied (3/4)."""
    x = np.array([[3.0, 2.0], [4.0, 1.0]])  # (runs, units)
    y = np.array([[1.0, 1.0]])
    assert probability_of_improvement(x, y) == pytest.approx((1.0 + 0.75) / 2)


def test_stratified_indices_keep_tasks():
    """Each replicate resamples within each task: position j draws a unit of j's task."""
    g = np.array([0, 0, 1, 1, 1, 2])
    ri, ui = stratified_bootstrap_indices(4, g, 500, np.random.default_rng(2))
    assert ri.shape == (500, 4) and ri.min() >= 0 and ri.max() == 3
    assert np.array_equal(g[ui], np.broadcast_to(g, ui.shape))
    # every member of a task is drawn somewhere (with 500 replicates, P(miss) ~ 0)
    assert set(np.unique(ui[:, 2:5])) == {2, 3, 4}


def test_same_generator_seed_same_interval():
    """Randomness only through the Generator: the same seed, bit-identical CIs."""
    x = np.random.default_rng(3).standard_normal((5, 40))
    a = iqm_ci(x, rng=np.random.default_rng(7), n_boot=300)
    b = iqm_ci(x, rng=np.random.default_rng(7), n_boot=300)
    assert a == b
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        iqm_ci(x, rng=7)


def _coverage(n_runs, n_units, M, seed):
    rng = np.random.default_rng(seed)
    mu = 3.0
    groups = np.repeat(np.arange(4), n_units // 4)
    hits = 0
    for _ in range(M):
        x = mu + rng.standard_normal((n_runs, n_units))
        _, (lo, hi) = iqm_ci(x, groups, rng=rng, n_boot=600)
        hits += lo <= mu <= hi
    return hits / M


def test_bootstrap_ci_coverage_of_a_known_centre():
    """Coverage of the 95 % stratified bootstrap CI of the IQM, one run x 160 normal
    units N(mu, 1) in 4 tasks (the unit resampling alone): the population IQM of a
    symmetric distribution is its centre mu. Over M = 300 independent data sets the
    coverage estimate has binomial standard error sqrt(0.95 * 0.05 / 300) = 0.0126; the
    percentile bootstrap at n = 160 under-covers by about 1 % (Efron & Tibshirani 1993,
    ch. 13), so the band 0.95 +- (3 x 0.0126 + 0.01) = +- 0.048 fails with probability
    below 0.3 % if the interval is right, and catches a 90 % or a 99 % interval."""
    assert abs(_coverage(1, 160, 300, 12345) - 0.95) < 0.048


def test_two_way_bootstrap_is_conservative_on_iid_scores():
    """Resampling runs and units together (the pigeonhole bootstrap, Owen 2007, Ann.
    Appl. Stat. 1(2)) counts the residual variance once per dimension: on i.i.d. scores
    (4 runs x 40 units) its variance is about twice the true one, so the nominal 95 %
    interval covers with probability 2 Phi(1.96 sqrt 2) - 1 = 0.9946. The estimate over
    300 data sets has standard error sqrt(0.9946 x 0.0054 / 300) = 0.0042: a coverage
    under 0.975 (more than 4.6 standard errors low) would mean the runs or the units
    are not resampled; the protocol's intervals are conservative, never liberal."""
    assert _coverage(4, 40, 300, 54321) > 0.975


def test_difference_ci_sign_and_paired_units():
    """X = Y + 2 on every unit: the IQM difference is 2 exactly (a shift moves the
    trimmed mean by the shift), and so is every paired bootstrap replicate when both have
    one run; PoI is 1 with a degenerate CI. With Y = X the difference CI contains 0."""
    rng = np.random.default_rng(4)
    y = rng.standard_normal(50) * 100
    d, (lo, hi) = iqm_difference_ci(y + 2.0, y, rng=np.random.default_rng(5), n_boot=400)
    assert d == pytest.approx(2.0, abs=1e-9)
    assert lo == pytest.approx(2.0, abs=1e-9) and hi == pytest.approx(2.0, abs=1e-9)
    p, (plo, phi) = poi_ci(y + 2.0, y, rng=np.random.default_rng(5), n_boot=400)
    assert p == plo == phi == 1.0
    x = rng.standard_normal((5, 50))
    d, (lo, hi) = iqm_difference_ci(x, x, rng=np.random.default_rng(6), n_boot=400)
    assert d == 0.0 and lo < 0.0 < hi


def test_retention_of_a_scaled_fidelity_is_the_scale():
    """Full-fidelity scores c times the surrogate's (agent and baseline, c = 0.8): the
    trimmed mean is scale-equivariant for c > 0 (sorting is kept), so the full gain is
    c times the surrogate gain in the point estimate and in every replicate (the same
    runs and units resampled at both fidelities): share kept c, CI (c, c) to rounding.
    Were the fidelities resampled apart, the CI would spread around c."""
    rng = np.random.default_rng(7)
    y = rng.standard_normal((1, 60)) * 50 + 300
    x = y + 40 + rng.standard_normal((5, 60)) * 5  # gain 40 +- noise: above 0 always
    c = 0.8
    r, (lo, hi) = retention_ci(c * x, c * y, x, y, rng=np.random.default_rng(8), n_boot=400)
    assert r == pytest.approx(c, rel=1e-12)
    assert lo == pytest.approx(c, rel=1e-12) and hi == pytest.approx(c, rel=1e-12)


def test_retention_without_a_surrogate_gain_is_undefined():
    """No surrogate gain (X = Y there): no share kept, the point is None and every
    replicate ranks below any share (the CI is (-inf, -inf))."""
    y = np.random.default_rng(9).standard_normal((1, 30))
    r, (lo, hi) = retention_ci(y + 1.0, y, y, y, rng=np.random.default_rng(1), n_boot=100)
    assert r is None and lo == hi == -np.inf


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="pair runs and units"):
        retention_ci(np.zeros((2, 3)), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)),
                     rng=np.random.default_rng(0))  # fmt: skip
    with pytest.raises(ValueError, match="same units"):
        probability_of_improvement(np.zeros((2, 3)), np.zeros((1, 4)))
    with pytest.raises(ValueError, match="groups must have one label per unit"):
        iqm_ci(np.zeros((2, 3)), [0, 1], rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="non-finite"):
        iqm_ci([[np.nan, 1.0]], rng=np.random.default_rng(0))
