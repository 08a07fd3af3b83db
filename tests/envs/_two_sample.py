"""Surrogate against full fidelity at random off-node states (shared by the fidelity tests
and ``experiments/surrogate_fidelity.py``).

At each state (speed, load, clearance, viscosity, roughness, unit) the full fidelity is
what ``BearingWearEnv(fidelity="full")`` computes there: the coupled cycle at the unit's
parameters (:func:`envs.backend.unit_params_to_sim`, rtol 3e-4, cold start), the unit's
structure and kurtogram band from its ``structure_seed``, and ``n_windows`` vibration
windows of the full pipeline; the surrogate draws ``n_windows`` feature vectors there
(:func:`envs.response.surrogate_response`, the unit's structure index).
"""

from __future__ import annotations

import math

import numpy as np

from envs._nodes import LOG_FEATURES
from envs.backend import EnvPhysics, UnitParams, unit_params_to_sim
from envs.response import surrogate_response
from envs.surrogate import structure_index
from simulator.vibration.features import FEATURE_NAMES

#: Drawn features (not the set-points), in the classifier's space (log of the positive).
DRAWN = np.array([n not in ("speed_rpm", "load_nm") for n in FEATURE_NAMES])


def random_states(n, seed):
    """``n`` states uniform over the env's box (log-uniform clearance 100-450 um)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        out.append(
            {
                "speed": rng.uniform(1500, 3000),
                "load": rng.uniform(50, 110),
                "clearance": math.exp(rng.uniform(math.log(100e-6), math.log(450e-6))),
                "viscosity": rng.uniform(0.008, 0.015),
                "roughness": rng.uniform(0.25e-6, 0.45e-6),
                "structure_seed": int(rng.integers(2**62)),
            }
        )
    return out


def node_states(grid, n, seed, roughness=None):
    """``n`` random states on the grid's nodes (random unit; roughness uniform over the
    env's range 0.25-0.45 um, or fixed), clearance above the grid's first node.

    The roughness is drawn whether or not it is fixed, so a fixed roughness changes
    nothing else: the same seed gives the same nodes and units either way."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        st = {
            "speed": float(rng.choice(grid.speed_rpm)),
            "load": float(rng.choice(grid.load_nm)),
            "clearance": float(rng.choice(grid.clearance[1:])),
            "viscosity": float(rng.choice(grid.viscosity)),
            "roughness": float(rng.uniform(0.25e-6, 0.45e-6)),
            "structure_seed": int(rng.integers(2**62)),
        }
        if roughness is not None:
            st["roughness"] = float(roughness)
        out.append(st)
    return out


def at_nodes(table, n_states=20, n_windows=32, seed=5, roughness=None, full_roughness=None):
    """(AUC surrogate vs full, AUC of the old Gaussian model vs full, h_min relative
    errors) at ``n_states`` random node states (:func:`node_states`, ``roughness``).

    ``full_roughness`` [m]: the full fidelity simulates every state at this roughness
    instead of the state's own (the surrogate still gets the state's), the switch that
    isolates the roughness's share of the AUC on otherwise identical states and windows."""
    states = node_states(table.grid, n_states, seed, roughness)
    F, S, G, hf, hs = [], [], [], [], []
    for i, st in enumerate(states):
        stf = st if full_roughness is None else {**st, "roughness": float(full_roughness)}
        f, h = full_sample(stf, n_windows, [1, i])
        s, h2 = surrogate_sample(table, st, n_windows, [2, i])
        F.append(f), S.append(s), hf.append(h), hs.append(h2)
        G.append(gaussian_sample(table, st, n_windows, [3, i]))
    groups = np.repeat(np.arange(len(states)), n_windows)
    auc = cv_auc(np.vstack(F), np.vstack(S), groups)
    auc_g = cv_auc(np.vstack(F), np.vstack(G), groups)
    return auc, auc_g, np.abs(np.array(hs) / np.array(hf) - 1)


def full_sample(st, n_windows, seed, physics=None):
    """(features (n_windows, F), h_min [m]) of the full fidelity at state ``st``."""
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint
    from simulator.vibration.monitoring import observe, select_band
    from simulator.vibration.structure import Structure

    ph = physics or EnvPhysics()
    # a new unit (100 um) worn to the state's clearance
    unit = UnitParams(100e-6, st["viscosity"], st["roughness"], 1.0, st["structure_seed"])
    p = unit_params_to_sim(unit, st["clearance"])
    res = simulate(OperatingPoint(st["speed"], st["load"]), p)
    structure = Structure.sample(np.random.default_rng(unit.structure_seed))
    band = select_band(structure, np.random.default_rng(unit.structure_seed)).band_hz
    rng = np.random.default_rng(seed)
    feats = np.array(
        [
            [f[k] for k in FEATURE_NAMES]
            for f in (
                observe(res, structure, rng, band=band, n_cycles=ph.n_cycles, fs=ph.fs)
                for _ in range(n_windows)
            )
        ]
    )
    return feats, min(float(res.hmin.min()), res.h_min_fine)


def surrogate_sample(table, st, n_windows, seed):
    """(features (n_windows, F), h_min [m]) of the surrogate at state ``st``."""
    q = np.tile(
        [st["speed"], st["load"], math.log(st["clearance"]), st["viscosity"],
         math.log(st["roughness"])],
        (n_windows, 1),
    )  # fmt: skip
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n_windows)]
    sidx = np.full(n_windows, structure_index(st["structure_seed"], table.n_structures))
    r = surrogate_response(table, q, np.ones(n_windows), rngs, sidx)
    return r["features"], float(r["hmin"][0])


def gaussian_sample(table, st, n_windows, seed):
    """The issue's old model, for a baseline: each feature ``mean + std * N(0, 1)``
    independently, from the bank's per-feature mean and std, clipped at 0 (the env's
    observation bounds) for the positive features."""
    q = table.query([st["speed"]], [st["load"]], [st["clearance"]], [st["viscosity"]],
                    [st["roughness"]])  # fmt: skip
    z = np.random.default_rng(seed).standard_normal((n_windows, len(FEATURE_NAMES)))
    f = q["feat_mean"][0] + q["feat_std"][0] * z
    f[:, LOG_FEATURES] = np.maximum(f[:, LOG_FEATURES], 1e-12)
    return f


def to_space(f):
    """Drawn features in the classifier's space: log of the positive ones."""
    x = np.array(f, dtype=float)
    x[:, LOG_FEATURES] = np.log(np.maximum(x[:, LOG_FEATURES], 1e-12))
    return x[:, DRAWN]


def cv_auc(a, b, groups):
    """Cross-validated ROC AUC of a standardised logistic regression separating sample
    ``a`` from sample ``b`` (rows: windows; ``groups[i]`` the state of row i of each).

    Folds hold out whole states (5-fold ``GroupKFold``): within a state the two samples
    come from different structures (the unit's own against a bank structure), so a
    classifier that saw a state's windows in training could tell them apart by the
    structure's level alone, which says nothing about the two distributions."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.metrics import roc_auc_score
    from sklearn.model_selection import GroupKFold, cross_val_predict
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    X = np.vstack([to_space(a), to_space(b)])
    y = np.r_[np.zeros(len(a)), np.ones(len(b))]
    clf = make_pipeline(StandardScaler(), LogisticRegression(max_iter=5000))
    g = np.r_[groups, groups]
    p = cross_val_predict(clf, X, y, groups=g, cv=GroupKFold(5), method="predict_proba")[:, 1]
    return float(roc_auc_score(y, p))


def median_spread(full_by_state, n_boot=400, seed=0):
    """Seed-to-seed spread of the full fidelity's pooled per-feature median: the standard
    deviation over a bootstrap of the states (each state's unit, structure and windows
    are one seed's draw), in the classifier's space."""
    rng = np.random.default_rng(seed)
    xs = [to_space(f) for f in full_by_state]
    n = len(xs)
    meds = np.array(
        [np.median(np.vstack([xs[i] for i in rng.integers(n, size=n)]), axis=0)
         for _ in range(n_boot)]
    )  # fmt: skip
    return meds.std(axis=0)


def compare(table, n_states=20, n_windows=32, seed=11):
    """Everything the fidelity tests assert, at ``n_states`` random states (one draw,
    ``seed``; a sequence of seeds: one draw per seed, pooled)."""
    seeds = (seed,) if np.ndim(seed) == 0 else tuple(seed)
    full, sur, gau, h_full, h_sur, draw = [], [], [], [], [], []
    for sd in seeds:
        for i, st in enumerate(random_states(n_states, sd)):
            f, h = full_sample(st, n_windows, [sd, i, 0])
            full.append(f)
            h_full.append(h)
            s, hs = surrogate_sample(table, st, n_windows, [sd, i, 1])
            sur.append(s)
            h_sur.append(hs)
            gau.append(gaussian_sample(table, st, n_windows, [sd, i, 2]))
            draw.append(sd)
    F, S, G = np.vstack(full), np.vstack(sur), np.vstack(gau)
    draw = np.array(draw)
    groups = np.repeat(np.arange(len(full)), n_windows)
    by_draw = {}
    for sd in seeds:
        k = np.flatnonzero(draw == sd)
        rows = np.concatenate([np.arange(j * n_windows, (j + 1) * n_windows) for j in k])
        by_draw[sd] = cv_auc(F[rows], S[rows], groups[rows])
    return {
        "auc": cv_auc(F, S, groups),
        "auc_by_draw": by_draw,
        "auc_gaussian": cv_auc(F, G, groups),
        "median_full": np.median(to_space(F), axis=0),
        "median_surrogate": np.median(to_space(S), axis=0),
        "median_spread": median_spread(full),
        "hmin_rel_err": np.abs(np.array(h_sur) / np.array(h_full) - 1.0),
        "names": [n for n, d in zip(FEATURE_NAMES, DRAWN, strict=True) if d],
    }


def hmin_rel_error(table, st):
    """Signed relative h_min error ``surrogate / full - 1`` at state ``st``, both at the
    state's roughness: the full fidelity's h_min as ``BearingWearEnv(fidelity="full")``
    computes it (the coupled cycle at the unit's parameters, the finer of the cycle's two
    h_min) against the table's interpolant."""
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint

    unit = UnitParams(100e-6, st["viscosity"], st["roughness"], 1.0, st["structure_seed"])
    res = simulate(
        OperatingPoint(st["speed"], st["load"]), unit_params_to_sim(unit, st["clearance"])
    )
    full = min(float(res.hmin.min()), res.h_min_fine)
    sur = float(
        table.query([st["speed"]], [st["load"]], [st["clearance"]], [st["viscosity"]],
                    [st["roughness"]])["hmin"][0]
    )  # fmt: skip
    return sur / full - 1


def hmin_errors(table, n, seed, progress=False):
    """Relative h_min errors ``|surrogate / full - 1|`` (:func:`hmin_rel_error`) at ``n``
    :func:`random_states` (``seed``), each at the unit's roughness."""
    states = random_states(n, seed)
    if progress:
        from tqdm import tqdm

        states = tqdm(states, desc=f"h_min, seed {seed}", leave=False)
    return np.array([abs(hmin_rel_error(table, st)) for st in states])


def hmin_interp_errors(table, n, seed, speed_max=None):
    """Signed relative h_min errors ``surrogate / full - 1`` of the interpolation alone:
    at ``n`` :func:`random_states` (``seed``; with ``speed_max`` [rpm] their speeds
    redrawn uniform in [1500, speed_max] from ``seed + 1``), both fidelities at the
    table's nominal roughness (the middle of its roughness axis, at which its h_min was
    simulated), so the unit's roughness takes no part (:func:`hmin_rel_error`). Returns
    (states, errors)."""
    g = table.grid
    rough = g.roughness[len(g.roughness) // 2]
    states = [{**st, "roughness": rough} for st in random_states(n, seed)]
    if speed_max is not None:
        rng = np.random.default_rng(seed + 1)
        for st in states:
            st["speed"] = float(rng.uniform(1500.0, speed_max))
    return states, np.array([hmin_rel_error(table, st) for st in states])


def roughness_sensitivity(
    n_states=12, n_windows=32, seed=31, roughness=(0.25e-6, 0.35e-6, 0.45e-6)
):
    """How much the full fidelity's features and h_min move with the unit's roughness at a
    fixed state (speed, load, clearance, viscosity) and unit (structure and band).

    At ``n_states`` :func:`random_states` (``seed``), for each roughness [m]: the full
    fidelity (:func:`full_sample`) with ``n_windows`` windows, seeds independent between
    roughnesses (``[seed, state, roughness index]``).

    Returns
    -------
    dict
        ``roughness_um`` (R,); ``hmin_um`` (n_states, R); ``shift_sd`` (n_states, F'):
        mean of the last roughness minus mean of the first, in the classifier's space
        (:func:`to_space`), over the pooled window standard deviation (for no effect,
        about N(0, 2 / n_windows)); ``z`` (n_states, F'): the shift over its standard
        error ``sd sqrt(2 / n_windows)``; ``z_mean`` (F',): the mean shift over states
        in units of its standard error (``sqrt(n_states)`` times the mean of ``z``);
        ``auc``: :func:`cv_auc` of the full fidelity at each pair of roughnesses (first
        against each other), the same states and units in both samples; ``names``.
    """
    states = random_states(n_states, seed)
    nr = len(roughness)
    raw = [[None] * nr for _ in states]
    hmin = np.empty((n_states, nr))
    for i, st in enumerate(states):
        for j, r in enumerate(roughness):
            raw[i][j], hmin[i, j] = full_sample({**st, "roughness": r}, n_windows, [seed, i, j])
    X = np.array([[to_space(f) for f in row] for row in raw])  # (S, R, W, F')
    sd = np.sqrt(X.var(axis=2, ddof=1).mean(axis=1))
    shift = (X[:, -1].mean(axis=1) - X[:, 0].mean(axis=1)) / sd
    z = shift / math.sqrt(2.0 / n_windows)
    groups = np.repeat(np.arange(n_states), n_windows)
    auc = {}
    for j in range(1, nr):
        a = np.vstack([row[0] for row in raw])
        b = np.vstack([row[j] for row in raw])
        auc[f"{roughness[0] * 1e6:g}-{roughness[j] * 1e6:g}"] = cv_auc(a, b, groups)
    return {
        "roughness_um": [r * 1e6 for r in roughness],
        "hmin_um": hmin * 1e6,
        "shift_sd": shift,
        "z": z,
        "z_mean": z.mean(axis=0) * math.sqrt(n_states),
        "auc": auc,
        "names": [n for n, d in zip(FEATURE_NAMES, DRAWN, strict=True) if d],
    }
