"""Aggregate statistics of RL evaluations: IQM, stratified bootstrap CIs, P(improvement).

After Agarwal et al. (2021), *Deep Reinforcement Learning at the Edge of the
Statistical Precipice*, NeurIPS (the ``rliable`` library), implemented here with numpy.

Scores are a matrix ``(n_runs, n_units)``: a row per training seed (a *run*; a
deterministic baseline has one row), a column per held-out unit. Units are grouped into
*tasks* (``groups``, one label per unit, e.g. quartiles of the unit's wear coefficient).

* :func:`iqm`: the interquartile mean of all scores, the mean of the middle 50 % (the
  25 % trimmed mean: ``floor(n / 4)`` values cut at each end, as
  ``scipy.stats.trim_mean(x, 0.25)``).
* Stratified bootstrap (rliable's ``StratifiedBootstrap``): each replicate resamples the
  runs with replacement and, within each task, its units with replacement, so every task
  keeps its size; the percentile interval of the replicates is the CI. Resampling both
  dimensions (the "pigeonhole" bootstrap, Owen 2007, Ann. Appl. Stat. 1(2)) is
  conservative: the seed-by-unit residual is counted once per dimension (on i.i.d.
  scores the variance is about doubled), so a CI that excludes 0 is a safe claim.
* :func:`probability_of_improvement`: ``P(X > Y)`` in the Mann-Whitney form,
  ``mean_{i,j} [x_i > y_j] + 0.5 [x_i = y_j]`` over the runs of X and Y on the same unit,
  averaged over units (rliable averages over tasks; here every unit is compared with
  itself, so the comparison is paired by unit).
* :func:`iqm_difference_ci`: ``IQM(X) - IQM(Y)`` with units resampled jointly (paired)
  and the runs of X and Y resampled independently.
* :func:`retention_ci`: the ratio of two such gains on the same runs and units at two
  fidelities (the share of a surrogate gain kept at full fidelity), one resample for both.

Every function that draws takes an explicit ``numpy.random.Generator``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "iqm",
    "mann_whitney_poi",
    "probability_of_improvement",
    "stratified_bootstrap_indices",
    "iqm_ci",
    "poi_ci",
    "iqm_difference_ci",
    "retention_ci",
    "DEFAULT_N_BOOT",
]

#: Bootstrap replicates by default: the Monte Carlo error of a 2.5 % percentile from
#: 2000 replicates is about ``sqrt(0.025 * 0.975 / 2000)`` = 0.35 % in probability.
DEFAULT_N_BOOT = 2000


def _check_rng(rng):
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def _scores(x, name="scores") -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.size == 0:
        raise ValueError(f"{name} must be a non-empty (n_runs, n_units) array, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values")
    return a


def _groups(groups, n_units) -> np.ndarray:
    if groups is None:
        return np.zeros(n_units, dtype=np.int64)
    g = np.asarray(groups)
    if g.shape != (n_units,):
        raise ValueError(f"groups must have one label per unit ({n_units}), got {g.shape}")
    _, inv = np.unique(g, return_inverse=True)
    return inv.astype(np.int64)


def _trimmed_rows(a: np.ndarray) -> np.ndarray:
    """IQM of each row of a 2-D array."""
    n = a.shape[-1]
    k = n // 4
    s = np.sort(a, axis=-1)
    return s[..., k : n - k].mean(axis=-1)


def iqm(x) -> float:
    """Interquartile mean of all values of ``x`` (the 25 % trimmed mean).

    Parameters
    ----------
    x : array_like
        Scores, any shape, non-empty and finite.
    """
    a = np.asarray(x, dtype=float).ravel()
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError("iqm needs a non-empty array of finite values")
    return float(_trimmed_rows(a[None])[0])


def mann_whitney_poi(x, y) -> float:
    """``P(X > Y) + P(X = Y) / 2`` estimated from two samples (all pairs).

    Equal to ``U / (n_x n_y)``, the Mann-Whitney U statistic of ``x`` normalised.
    """
    a = np.asarray(x, dtype=float).ravel()
    b = np.asarray(y, dtype=float).ravel()
    if a.size == 0 or b.size == 0:
        raise ValueError("mann_whitney_poi needs two non-empty samples")
    d = a[:, None] - b[None, :]
    return float(np.mean((d > 0) + 0.5 * (d == 0)))


def _poi_batched(x, y):
    """Per-unit Mann-Whitney PoI averaged over units; x (B, Rx, U), y (B, Ry, U)."""
    d = x[:, :, None, :] - y[:, None, :, :]
    return np.mean((d > 0) + 0.5 * (d == 0), axis=(1, 2, 3))


def probability_of_improvement(x, y) -> float:
    """Probability that X beats Y on a unit, averaged over units.

    Parameters
    ----------
    x, y : array_like
        Scores ``(n_runs, n_units)`` (1-D: one run) on the same units, in the same order.
    """
    a, b = _scores(x, "x"), _scores(y, "y")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y must score the same units: {a.shape[1]} != {b.shape[1]}")
    return float(_poi_batched(a[None], b[None])[0])


def stratified_bootstrap_indices(n_runs: int, groups, n_boot: int, rng):
    """Index arrays of ``n_boot`` stratified bootstrap replicates.

    Returns
    -------
    (ndarray, ndarray)
        ``run_idx`` of shape ``(n_boot, n_runs)`` (runs with replacement) and
        ``unit_idx`` of shape ``(n_boot, n_units)`` (within each task, its units with
        replacement; positions of a task keep that task).
    """
    from simulator._validation import check_range

    rng = _check_rng(rng)
    check_range("n_boot", n_boot, 1, 10**7)
    check_range("n_runs", n_runs, 1, 10**7)
    if groups is None:
        raise ValueError("groups is required (one label per unit)")
    g = _groups(groups, np.asarray(groups).size)
    runs = rng.integers(0, n_runs, size=(n_boot, n_runs))
    units = np.empty((n_boot, g.size), dtype=np.int64)
    for k in range(int(g.max()) + 1):
        members = np.flatnonzero(g == k)
        units[:, members] = members[rng.integers(0, members.size, size=(n_boot, members.size))]
    return runs, units


def _resample(a, runs, units):
    """``(n_boot, n_runs, n_units)`` replicates of the score matrix ``a``."""
    return a[runs[:, :, None], units[:, None, :]]


def _ci(reps, confidence, method="linear"):
    from simulator._validation import check_range

    check_range("confidence", confidence, 0.0, 1.0, lo_open=True)
    if confidence >= 1.0:
        raise ValueError(f"confidence={confidence} must be < 1")
    a = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(reps, [a, 1.0 - a], method=method)
    return float(lo), float(hi)


def iqm_ci(scores, groups=None, *, rng, n_boot=DEFAULT_N_BOOT, confidence=0.95):
    """IQM of ``scores`` and its stratified bootstrap percentile CI.

    Returns
    -------
    (float, (float, float))
        Point estimate and ``(low, high)``.
    """
    a = _scores(scores)
    g = _groups(groups, a.shape[1])
    ri, ui = stratified_bootstrap_indices(a.shape[0], g, n_boot, rng)
    reps = _trimmed_rows(_resample(a, ri, ui).reshape(n_boot, -1))
    return iqm(a), _ci(reps, confidence)


def _paired_indices(n_x, n_y, groups, n_units, rng, n_boot):
    """Replicate indices of a paired comparison: X's runs and the units (stratified),
    then Y's runs, drawn independently of X's."""
    g = _groups(groups, n_units)
    rng = _check_rng(rng)
    ra, ui = stratified_bootstrap_indices(n_x, g, n_boot, rng)
    rb = rng.integers(0, n_y, size=(n_boot, n_y))
    return ra, rb, ui


def _paired(x, y, groups, rng, n_boot):
    a, b = _scores(x, "x"), _scores(y, "y")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y must score the same units: {a.shape[1]} != {b.shape[1]}")
    ra, rb, ui = _paired_indices(a.shape[0], b.shape[0], groups, a.shape[1], rng, n_boot)
    return a, b, _resample(a, ra, ui), _resample(b, rb, ui)


def poi_ci(x, y, groups=None, *, rng, n_boot=DEFAULT_N_BOOT, confidence=0.95):
    """:func:`probability_of_improvement` of X over Y and its stratified bootstrap CI."""
    a, b, xa, yb = _paired(x, y, groups, rng, n_boot)
    reps = _poi_batched(xa, yb)
    return probability_of_improvement(a, b), _ci(reps, confidence)


def iqm_difference_ci(x, y, groups=None, *, rng, n_boot=DEFAULT_N_BOOT, confidence=0.95):
    """``IQM(X) - IQM(Y)`` and its stratified bootstrap CI (units paired)."""
    a, b, xa, yb = _paired(x, y, groups, rng, n_boot)
    reps = _trimmed_rows(xa.reshape(n_boot, -1)) - _trimmed_rows(yb.reshape(n_boot, -1))
    return iqm(a) - iqm(b), _ci(reps, confidence)


def retention_ci(
    x_full, y_full, x_surr, y_surr, groups=None, *, rng, n_boot=DEFAULT_N_BOOT, confidence=0.95
):
    """Share of a gain kept from one fidelity to another, and its stratified bootstrap CI.

    The ratio ``(IQM(X_full) - IQM(Y_full)) / (IQM(X_surr) - IQM(Y_surr))`` of two paired
    IQM gains on the same runs and units (the full-fidelity check: X the agent's runs, Y
    the baseline's). Each replicate draws one set of runs and units and applies it to
    both fidelities, so the ratio's CI carries the pairing; replicates whose surrogate
    gain is not above zero have no share kept and count as below every other (a
    conservative percentile CI).

    Parameters
    ----------
    x_full, x_surr : array_like
        ``(n_runs, n_units)`` scores of X at each fidelity (same runs, same units).
    y_full, y_surr : array_like
        ``(n_runs_y, n_units)`` scores of Y.
    groups : array_like, optional
        Task label per unit (stratification).

    Returns
    -------
    (float or None, (float, float))
        The point estimate (None if the surrogate gain is not above zero) and the CI.
    """
    xf, xs = _scores(x_full, "x_full"), _scores(x_surr, "x_surr")
    yf, ys = _scores(y_full, "y_full"), _scores(y_surr, "y_surr")
    if xf.shape != xs.shape or yf.shape != ys.shape or xf.shape[1] != yf.shape[1]:
        raise ValueError(
            f"scores must pair runs and units across fidelities: x {xf.shape} / {xs.shape}, "
            f"y {yf.shape} / {ys.shape}"
        )
    ra, rb, ui = _paired_indices(xf.shape[0], yf.shape[0], groups, xf.shape[1], rng, n_boot)

    def gain(x, y):
        xa, yb = _resample(x, ra, ui), _resample(y, rb, ui)
        return _trimmed_rows(xa.reshape(n_boot, -1)) - _trimmed_rows(yb.reshape(n_boot, -1))

    gs, gf = gain(xs, ys), gain(xf, yf)
    reps = np.where(gs > 0, gf / np.where(gs > 0, gs, 1.0), -np.inf)
    d_s = iqm(xs) - iqm(ys)
    point = (iqm(xf) - iqm(yf)) / d_s if d_s > 0 else None
    # replicates' own values (no interpolation towards a -inf)
    return point, _ci(reps, confidence, method="inverted_cdf")
