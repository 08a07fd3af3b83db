"""Baselines of the evaluation protocol, each selected or tuned on training units only.

=============== ===========================================================================
name            what it is
=============== ===========================================================================
best_constant   the constant set-point of a speed x load grid (default 5 x 5 over the env's
                ranges) with the highest mean energy delivered on the training units
threshold       condition-based derating: set-point ``before`` until the knock indicator
                ``knock_ratio`` of the observation exceeds ``threshold`` [-], then set-point
                ``after`` (latched); threshold and both set-points tuned over a grid on the
                training units, by mean energy
oracle          an upper bound that knows the unit: for each unit the best constant of the
                grid *on that unit itself* (the same reset seed, so in a stochastic env the
                same realisation); it is not a policy of the observations
random          uniform actions, from a Generator seeded by ``(seed, unit seed)``
ae_binned       (``obs_mode="features+ae"`` only) probe, then commit: ``probe_steps`` steps at
                a probe set-point, then the set-point of the bin the unit's mean
                acoustic-emission reading falls in; bins (training-unit quantiles, their
                number chosen by cross-validation) and each bin's set-point tuned on the
                training units by mean energy (:func:`tune_ae_binned`)
=============== ===========================================================================

The batched policies here follow :mod:`agents.evaluation.runner`'s protocol; their
per-unit actions depend only on the unit's own observations and seed, so a unit's
result does not depend on the batch it runs in.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from agents.policies import ae_bin
from simulator._validation import check_range

__all__ = [
    "BASELINES",
    "OPTIONAL_BASELINES",
    "ALL_BASELINES",
    "SetpointGrid",
    "ConstantSetpoint",
    "KnockDerating",
    "UniformRandom",
    "PerUnitSetpoint",
    "AEBinnedSetpoint",
    "ae_bin",
    "tune_best_constant",
    "tune_ae_binned",
    "tune_threshold",
    "oracle",
    "DEFAULT_THRESHOLDS",
]

#: Baseline names of the protocol (its default set).
BASELINES = ("best_constant", "threshold", "oracle", "random")
#: Baselines the protocol runs when asked: ``ae_binned`` needs ``obs_mode="features+ae"``
#: and ``best_constant`` (its probe set-point).
OPTIONAL_BASELINES = ("ae_binned",)
#: Every name the protocol accepts, in its table order.
ALL_BASELINES = BASELINES + OPTIONAL_BASELINES

#: Knock-ratio thresholds of the threshold tuning grid [-]: healthy bearings read about
#: 1 (single records 0.9-1.2, ``agents.policies``); 1.5 is the packaged default.
DEFAULT_THRESHOLDS = (1.2, 1.5, 2.0, 3.0)


def _physics(env):
    u = getattr(env, "unwrapped", env)
    ph = getattr(u, "physics", None)
    if ph is None:
        raise TypeError(f"env {env!r} has no physics; expected a bigend env or vector env")
    return ph


def _action(env, speed_rpm, load_nm):
    from agents.policies import setpoint_to_action

    return np.asarray(setpoint_to_action(env, speed_rpm, load_nm), dtype=np.float32)


@dataclass(frozen=True)
class SetpointGrid:
    """A speed x load grid of constant set-points, evenly spaced over the env's ranges.

    Attributes
    ----------
    n_speed, n_load : int
        Points per axis (>= 1; 1 takes the middle of the range).
    """

    n_speed: int = 5
    n_load: int = 5

    def __post_init__(self):
        check_range("n_speed", self.n_speed, 1, 101)
        check_range("n_load", self.n_load, 1, 101)

    def points(self, physics) -> list[tuple[float, float]]:
        """``[(speed_rpm, load_nm), ...]`` [rpm, N m], speed-major."""

        def axis(lo, hi, n):
            return [0.5 * (lo + hi)] if n == 1 else [float(v) for v in np.linspace(lo, hi, n)]

        s = axis(*physics.speed_range_rpm, self.n_speed)
        ld = axis(*physics.load_range_nm, self.n_load)
        return [(a, b) for a in s for b in ld]


# ---------------------------------------------------------------------- batched policies
class ConstantSetpoint:
    """Fixed set-point ``speed_rpm`` [rpm], ``load_nm`` [N m]."""

    def __init__(self, speed_rpm: float, load_nm: float, name: str = "constant"):
        self.speed_rpm = float(speed_rpm)
        self.load_nm = float(load_nm)
        self.name = name
        self._a = None

    def start(self, env, unit_seeds) -> None:
        self._a = np.tile(_action(env, self.speed_rpm, self.load_nm), (len(unit_seeds), 1))

    def act(self, obs, info=None):
        return self._a.copy()

    def __repr__(self):
        return f"ConstantSetpoint({self.speed_rpm:g} rpm, {self.load_nm:g} N m)"


class PerUnitSetpoint:
    """A constant set-point chosen per unit: ``setpoints[unit_seed] = (speed_rpm, load_nm)``."""

    def __init__(self, setpoints: Mapping[int, tuple[float, float]], name: str = "oracle"):
        self.setpoints = {int(k): (float(v[0]), float(v[1])) for k, v in setpoints.items()}
        self.name = name
        self._a = None

    def start(self, env, unit_seeds) -> None:
        missing = [int(s) for s in unit_seeds if int(s) not in self.setpoints]
        if missing:
            raise ValueError(f"no set-point for unit seed(s) {missing[:5]}")
        self._a = np.stack([_action(env, *self.setpoints[int(s)]) for s in unit_seeds])

    def act(self, obs, info=None):
        return self._a.copy()


class KnockDerating:
    """Set-point ``before`` until ``obs[knock_ratio] > threshold``, then ``after``.

    The rule of :class:`agents.policies.ThresholdPolicy` (which runs harsh, then gentle)
    with both set-points free. The knock indicator is read from the observation (never
    ground truth), so the env needs ``obs_mode="features"``.

    Parameters
    ----------
    threshold : float
        Knock-ratio alarm level [-], in (0, 1e6].
    before, after : (float, float)
        Set-points ``(speed_rpm, load_nm)`` [rpm, N m] before and after the alarm.
    latch : bool
        Stay at ``after`` once the alarm fired (default).
    """

    def __init__(self, threshold, before, after, latch: bool = True, name: str = "threshold"):
        self.threshold = check_range("threshold", threshold, 0.0, 1e6, lo_open=True)
        self.before = (float(before[0]), float(before[1]))
        self.after = (float(after[0]), float(after[1]))
        self.latch = bool(latch)
        self.name = name
        self.alarmed = None

    def start(self, env, unit_seeds) -> None:
        from agents.policies import knock_index

        self._k = knock_index(env)
        if self._k is None:
            raise ValueError("the threshold rule reads knock_ratio: it needs obs_mode='features'")
        n = len(unit_seeds)
        self._b = np.tile(_action(env, *self.before), (n, 1))
        self._f = np.tile(_action(env, *self.after), (n, 1))
        self.alarmed = np.zeros(n, dtype=bool)

    def act(self, obs, info=None):
        over = np.asarray(obs)[:, self._k] > self.threshold
        self.alarmed = over | (self.alarmed if self.latch else False)
        return np.where(self.alarmed[:, None], self._f, self._b)

    def __repr__(self):
        return (
            f"KnockDerating(threshold={self.threshold:g}, before={self.before}, "
            f"after={self.after}, latch={self.latch})"
        )


class AEBinnedSetpoint:
    """Probe, then commit by the acoustic-emission reading (``obs_mode="features+ae"``).

    The first ``probe_steps`` actions are the ``probe`` set-point; the readings of the AE
    column (the observation's last) after them are averaged, and from then on the unit
    runs at ``setpoints[k]``, ``k`` the bin of ``edges`` (increasing, in dB) that the
    mean falls in (``numpy.searchsorted``, right side: ``len(edges) + 1`` bins). The
    observation after reset (taken at the env's mid set-point) is not counted.

    Parameters
    ----------
    probe : (float, float)
        Probe set-point ``(speed_rpm, load_nm)``.
    probe_steps : int
        Steps at the probe, in [1, 1000].
    edges : sequence of float
        Bin edges [dB], increasing (may be empty: one bin).
    setpoints : sequence of (float, float)
        One set-point per bin, ``len(edges) + 1``.
    """

    def __init__(self, probe, probe_steps, edges, setpoints, name: str = "ae_binned"):
        from simulator._validation import check_int

        self.probe = (float(probe[0]), float(probe[1]))
        self.probe_steps = check_int("probe_steps", probe_steps, 1, 1000)
        self.edges = np.asarray([float(e) for e in edges], dtype=np.float64)
        if np.any(np.diff(self.edges) <= 0) or not np.all(np.isfinite(self.edges)):
            raise ValueError(f"edges={list(self.edges)} must be finite and increasing")
        self.setpoints = [(float(a), float(b)) for a, b in setpoints]
        if len(self.setpoints) != self.edges.size + 1:
            raise ValueError(
                f"setpoints has {len(self.setpoints)} entries; edges={list(self.edges)} "
                f"make {self.edges.size + 1} bins"
            )
        self.name = name
        self._probe = None

    @classmethod
    def from_record(cls, rec, name: str = "ae_binned") -> AEBinnedSetpoint:
        """The rule of a ``baselines.json`` record (``probe``, ``probe_steps``,
        ``edges_db``, ``bin_setpoints``: ``agents.evaluation.protocol``)."""
        return cls(rec["probe"], rec["probe_steps"], rec["edges_db"], rec["bin_setpoints"], name)

    def start(self, env, unit_seeds) -> None:
        u = getattr(env, "unwrapped", env)
        if getattr(u, "obs_mode", None) != "features+ae":
            raise ValueError(
                f"the ae_binned rule reads the acoustic-emission column: it needs "
                f"obs_mode='features+ae', got obs_mode={getattr(u, 'obs_mode', None)!r}"
            )
        from agents.policies import ProbeCommitBatch

        bins = np.stack([_action(env, *sp) for sp in self.setpoints])
        self._probe = ProbeCommitBatch(
            _action(env, *self.probe),
            self.probe_steps,
            lambda idx, mean: bins[ae_bin(self.edges, mean[:, -1])],
        )
        self._probe.start(len(unit_seeds))

    @property
    def probe_level(self):
        """Each unit's mean probe reading [dB] (NaN until its probe ends; None before
        :meth:`start`)."""
        p = getattr(self, "_probe", None)
        if p is None:
            return None
        return p.mean[:, -1].copy() if p.mean is not None else np.full(p._k.size, np.nan)

    def act(self, obs, info=None):
        return self._probe.act(obs)

    def __repr__(self):
        return (
            f"AEBinnedSetpoint(probe={self.probe}, probe_steps={self.probe_steps}, "
            f"edges={[round(float(e), 3) for e in self.edges]}, setpoints={self.setpoints})"
        )


class UniformRandom:
    """Uniform actions in ``[-1, 1]^2``; unit ``s`` draws from ``default_rng([seed, s])``."""

    def __init__(self, seed: int = 0, name: str = "random"):
        self.seed = int(check_range("seed", seed, 0, 2**63 - 1))
        self.name = name
        self._rngs = None

    def start(self, env, unit_seeds) -> None:
        self._rngs = [np.random.default_rng([self.seed, int(s)]) for s in unit_seeds]

    def act(self, obs, info=None):
        return np.stack([g.uniform(-1.0, 1.0, 2) for g in self._rngs]).astype(np.float32)


# ---------------------------------------------------------------------- tuning
def _grid_table(runner, unit_seeds, points, progress, desc):
    """Per-unit KPIs of every constant set-point: a long DataFrame."""
    import pandas as pd

    frames = []
    it = points
    if progress:
        from tqdm import tqdm

        it = tqdm(points, desc=desc, unit="set-point")
    for s, ld in it:
        df, _ = runner.run(unit_seeds, ConstantSetpoint(s, ld))
        df.insert(0, "load_nm", ld)
        df.insert(0, "speed_rpm", s)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def tune_best_constant(runner, train_seeds: Sequence[int], grid=None, *, progress=False):
    """The constant set-point of ``grid`` with the highest mean energy on ``train_seeds``.

    Parameters
    ----------
    runner : agents.evaluation.runner.UnitRunner
    train_seeds : sequence of int
        Training units (disjoint from the held-out ones).
    grid : SetpointGrid, optional
        Default 5 x 5.

    Returns
    -------
    (ConstantSetpoint, pandas.DataFrame)
        The policy (``name="best_constant"``) and the grid's mean KPIs per set-point
        (``speed_rpm``, ``load_nm``, ``energy_kwh``, ``return_kwh``, ``failure_rate``,
        ``life_h``), best first.
    """
    grid = grid or SetpointGrid()
    ph = runner.physics
    long = _grid_table(runner, train_seeds, grid.points(ph), progress, "best constant")
    table = (
        long.groupby(["speed_rpm", "load_nm"], sort=False)
        .agg(
            energy_kwh=("energy_kwh", "mean"),
            return_kwh=("return_kwh", "mean"),
            failure_rate=("failed", "mean"),
            life_h=("life_h", "mean"),
        )
        .reset_index()
    )
    # stable sort: ties keep the grid order, so the choice is deterministic
    table = table.sort_values("energy_kwh", ascending=False, kind="stable").reset_index(drop=True)
    best = table.iloc[0]
    pol = ConstantSetpoint(best["speed_rpm"], best["load_nm"], name="best_constant")
    return pol, table


def tune_threshold(
    runner,
    train_seeds: Sequence[int],
    *,
    thresholds: Sequence[float] = DEFAULT_THRESHOLDS,
    setpoint_grid=None,
    extra_pairs=(),
    progress=False,
):
    """The knock-derating rule with the highest mean energy on ``train_seeds``.

    Every threshold of ``thresholds`` and every ordered pair of distinct set-points
    ``(before, after)`` of ``setpoint_grid`` (default 3 x 3) where ``after`` delivers
    less power than ``before`` (a derating), plus the pairs of ``extra_pairs``
    (``((speed_rpm, load_nm), (speed_rpm, load_nm))``, each a derating; the protocol
    passes the best constant set-point with every lower-power point of its grid), is run
    on the training units.

    Returns
    -------
    (KnockDerating, pandas.DataFrame)
        The policy (``name="threshold"``) and the mean KPIs of every candidate, best
        first (columns ``threshold``, ``before_speed_rpm``, ``before_load_nm``,
        ``after_speed_rpm``, ``after_load_nm``, ``energy_kwh``, ``return_kwh``,
        ``failure_rate``, ``life_h``).
    """
    import pandas as pd

    grid = setpoint_grid or SetpointGrid(3, 3)
    thresholds = [check_range("thresholds", t, 0.0, 1e6, lo_open=True) for t in thresholds]
    if not thresholds:
        raise ValueError("thresholds must not be empty")
    ph = runner.physics
    pts = grid.points(ph)
    pairs = [(b, a) for b in pts for a in pts if a[0] * a[1] < b[0] * b[1]]
    for b, a in extra_pairs:
        b, a = (float(b[0]), float(b[1])), (float(a[0]), float(a[1]))
        if not a[0] * a[1] < b[0] * b[1]:
            raise ValueError(f"extra_pairs: after={a} must deliver less power than before={b}")
        if (b, a) not in pairs:
            pairs.append((b, a))
    if not pairs:
        raise ValueError(f"setpoint_grid={grid} has no pair of set-points to derate between")
    cands = [(t, b, a) for t in thresholds for b, a in pairs]
    it = cands
    if progress:
        from tqdm import tqdm

        it = tqdm(cands, desc="threshold rule", unit="rule")
    rows = []
    for t, b, a in it:
        df, _ = runner.run(train_seeds, KnockDerating(t, b, a))
        rows.append(
            {
                "threshold": t,
                "before_speed_rpm": b[0],
                "before_load_nm": b[1],
                "after_speed_rpm": a[0],
                "after_load_nm": a[1],
                "energy_kwh": float(df["energy_kwh"].mean()),
                "return_kwh": float(df["return_kwh"].mean()),
                "failure_rate": float(df["failed"].mean()),
                "life_h": float(df["life_h"].mean()),
            }
        )
    table = pd.DataFrame(rows)
    table = table.sort_values("energy_kwh", ascending=False, kind="stable").reset_index(drop=True)
    r = table.iloc[0]
    pol = KnockDerating(
        r["threshold"],
        (r["before_speed_rpm"], r["before_load_nm"]),
        (r["after_speed_rpm"], r["after_load_nm"]),
        name="threshold",
    )
    return pol, table


def _bin_choice(levels, energy, n_bins):
    """Quantile edges of ``levels`` for ``n_bins`` bins and each bin's column of
    ``energy`` (units x set-points) with the highest mean (ties: the first)."""
    fin = levels[np.isfinite(levels)]
    q = np.arange(1, n_bins) / n_bins
    edges = np.quantile(fin, q) if n_bins > 1 and fin.size else np.array([])
    edges = np.unique(edges)
    k = ae_bin(edges, levels)
    choice = []
    for b in range(edges.size + 1):
        m = k == b
        col = energy[m].mean(axis=0) if m.any() else energy.mean(axis=0)
        choice.append(int(np.argmax(col)))
    return edges, choice


def tune_ae_binned(
    runner,
    train_seeds: Sequence[int],
    probe,
    *,
    probe_steps: int = 4,
    n_bins=(1, 2, 3, 4, 5, 6),
    grid=None,
    folds: int = 5,
    progress=False,
):
    """The probe-then-commit rule of :class:`AEBinnedSetpoint`, tuned on ``train_seeds``.

    Every set-point ``p`` of ``grid`` (default 5 x 5) is run as "probe, then ``p``" on
    every training unit; the probe phase is the same in every run (the same seeds and
    actions), so each unit's mean probe reading is one number, and a rule's result on a
    unit is its column of the table: the tuning is exact, not a surrogate of the rule.
    For a number of bins, the edges are quantiles of the training units' probe readings
    and each bin takes the set-point of highest mean energy over its units. The number of
    bins is chosen among ``n_bins`` by ``folds``-fold cross-validation on the training
    units (mean held-out-fold energy; ties: the fewer bins), then refitted on all of them.

    Returns
    -------
    (AEBinnedSetpoint, dict)
        The policy and a record: ``probe_levels_db`` per training unit, the per-unit
        energy table (``energy_kwh``: units x set-points), ``setpoints``, the CV energy
        per bin count (``cv_energy_kwh``), and the chosen ``n_bins``.
    """
    from simulator._validation import check_int

    grid = grid or SetpointGrid()
    folds = check_int("folds", folds, 2, 100)
    cands = [check_int("n_bins", b, 1, 50) for b in n_bins]
    seeds = [int(s) for s in train_seeds]
    pts = grid.points(runner.physics)
    it = pts
    if progress:
        from tqdm import tqdm

        it = tqdm(pts, desc="ae_binned", unit="set-point")
    energy = np.empty((len(seeds), len(pts)))
    levels = None
    for j, sp in enumerate(it):
        pol = AEBinnedSetpoint(probe, probe_steps, [], [sp])
        df, _ = runner.run(seeds, pol)
        energy[:, j] = df["energy_kwh"].to_numpy()
        lv = pol.probe_level.copy()
        if levels is None:
            levels = lv
        elif not np.array_equal(levels, lv, equal_nan=True):
            raise RuntimeError("the probe readings differ between runs: the env is not seeded")
    # a unit that failed within the probe has no full probe mean: it bins as the loudest
    levels = np.where(np.isnan(levels), np.inf, levels)
    n = len(seeds)
    fold = np.arange(n) % folds
    cv = {}
    for b in cands:
        tot = 0.0
        for f in range(folds):
            tr, te = fold != f, fold == f
            edges, choice = _bin_choice(levels[tr], energy[tr], b)
            k = ae_bin(edges, levels[te])
            tot += energy[te][np.arange(te.sum()), np.asarray(choice)[k]].sum()
        cv[b] = tot / n
    best = max(cands, key=lambda b: (cv[b], -b))
    edges, choice = _bin_choice(levels, energy, best)
    pol = AEBinnedSetpoint(probe, probe_steps, edges, [pts[c] for c in choice])
    rec = {
        "probe": [float(probe[0]), float(probe[1])],
        "probe_steps": int(probe_steps),
        "train_seeds": seeds,
        "probe_levels_db": [float(v) if np.isfinite(v) else None for v in levels],
        "setpoints": [[float(a), float(b)] for a, b in pts],
        "energy_kwh": energy.tolist(),
        "cv_energy_kwh": {str(b): float(v) for b, v in cv.items()},
        "n_bins": int(best),
        "edges_db": [float(e) for e in edges],
        "bin_setpoints": [[float(a), float(b)] for a, b in pol.setpoints],
    }
    return pol, rec


def oracle(runner, unit_seeds: Sequence[int], grid=None, *, progress=False):
    """Per-unit best constant set-point: the grid search run on each unit itself.

    Returns
    -------
    (PerUnitSetpoint, pandas.DataFrame)
        The policy (``name="oracle"``) and the long table of every set-point on every
        unit (``speed_rpm``, ``load_nm`` and the runner's KPI columns).
    """
    grid = grid or SetpointGrid()
    ph = runner.physics
    long = _grid_table(runner, unit_seeds, grid.points(ph), progress, "oracle")
    # first maximum in grid order per unit (deterministic tie-break)
    idx = long.groupby("unit_seed", sort=False)["energy_kwh"].idxmax()
    best = long.loc[idx]
    sp = {int(r.unit_seed): (r.speed_rpm, r.load_nm) for r in best.itertuples()}
    return PerUnitSetpoint(sp, name="oracle"), long
