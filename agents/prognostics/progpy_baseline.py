"""The model-based baseline on ProgPy: a particle filter on :class:`BearingWearModel`
estimates each test unit's state from its features, and ``MonteCarlo`` predicts its RUL.

Per test unit (its parameters unknown, as to any prognoser):

1. **Prior**: ``num_particles`` new units from the env's unit distribution (initial
   clearance U(90, 110) um, wear multiplier log-U(0.5, 2)); viscosity and roughness at the
   middle of their ranges (the model cannot see them).
2. **Filter**: ProgPy's ``ParticleFilter`` over the unit's rows in time order,
   ``estimate(t, u, z)`` with ``t`` the service hours, ``u`` the row's set-point and ``z``
   the observed outputs (``knock_ratio``, ``hor``); process
   noise: the env's contamination events and a roughening jitter
   (:mod:`agents.prognostics.progpy_model`); measurement noise: the table's run-to-run
   std at a new unit's state times ``noise_inflation``;
   systematic resampling from a seeded Generator. The env's observation of a step is taken
   at the clearance before that step's wear, the filter compares it with the state after
   it: a lag of one step (25 h) of wear.
3. **Prediction**: at every row, the RUL of each particle if the row's set-point is held
   (:meth:`BearingWearModel.rul_hold`, the env's ``rul_h`` definition), and the point
   prediction their median, capped at ``max_rul_h``; at the truncation point of a test
   unit ProgPy's ``MonteCarlo`` over the filter's particles with the held set-point as its
   future loading (``dt`` to the next event, :func:`event_dt`) gives the RUL distribution,
   whose median is the point prediction there (the two agree: without process noise in the
   prediction each Monte-Carlo sample is one particle's ``rul_hold``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from simulator._validation import check_range

__all__ = [
    "ProgPyConfig",
    "track_unit",
    "progpy_predict",
    "monte_carlo_rul",
    "physics_of_dataset",
    "FULL_NOISE_INFLATION",
]

#: ``noise_inflation`` on full-fidelity data: the full fidelity samples a structural transfer
#: function per unit, the table's feature std is the nominal structure's run-to-run spread
#: only; 2 is a stated choice (not fitted on test units).
FULL_NOISE_INFLATION = 2.0


@dataclass(frozen=True)
class ProgPyConfig:
    """Settings of the ProgPy baseline.

    Attributes
    ----------
    num_particles : int
        Particles of the filter.
    max_rul_h : float
        Cap of the point prediction [h] (a hold that never fails predicts the cap).
    noise_inflation : float
        Factor on the table's feature std in the filter's likelihood [-] (above 1 for data
        whose features vary more than the surrogate's, e.g. per-unit structures).
    clearance_jitter, multiplier_jitter : float
        Roughening of the wear depth and the log wear multiplier per sqrt(25 h) [-].
    n_samples : int
        Monte-Carlo samples at the truncation point.
    seed : int
        Seed; unit ``k`` uses ``numpy.random.default_rng([seed, k])``.
    """

    num_particles: int = 200
    max_rul_h: float = 3000.0
    noise_inflation: float = 1.0
    clearance_jitter: float = 0.05
    multiplier_jitter: float = 0.05
    n_samples: int = 100
    seed: int = 0

    def __post_init__(self):
        check_range("num_particles", self.num_particles, 2, 1_000_000)
        check_range("max_rul_h", self.max_rul_h, 0.0, None, lo_open=True, unit="h")
        check_range("noise_inflation", self.noise_inflation, 0.0, 1e3, lo_open=True)
        check_range("clearance_jitter", self.clearance_jitter, 0.0, 1.0)
        check_range("multiplier_jitter", self.multiplier_jitter, 0.0, 1.0)
        check_range("n_samples", self.n_samples, 1, 1_000_000)
        check_range("seed", self.seed, 0, 2**63 - 1)


def _model(table, physics, cfg: ProgPyConfig, rng, outputs=None):
    from .progpy_model import BearingWearModel

    m = BearingWearModel(
        table,
        physics,
        outputs=outputs,
        contamination_noise=True,
        clearance_jitter=cfg.clearance_jitter,
        multiplier_jitter=cfg.multiplier_jitter,
        seed=int(rng.integers(2**62)),
    )
    m.parameters["measurement_noise"] = {
        k: float(v) * cfg.noise_inflation for k, v in m.parameters["measurement_noise"].items()
    }
    return m


def _columns(model, feature_columns):
    """The frame column of each model output (dataset feature columns may carry a prefix)."""
    cols = {}
    for o in model.outputs:
        exact = [c for c in feature_columns if c == o]
        pref = [c for c in feature_columns if c != o and c.endswith(o)]
        if exact or len(pref) == 1:
            cols[o] = (exact or pref)[0]
        else:
            raise ValueError(f"feature_columns: no column for the output {o!r}")
    return cols


def track_unit(g: pd.DataFrame, model, cfg: ProgPyConfig, rng, feature_columns, *, mc_at=None):
    """Run the filter over one unit's rows (sorted by step).

    Returns
    -------
    pandas.DataFrame
        Per row: ``unit``, ``step``, ``operating_hours``, ``rul_pred_h`` (median of the
        particles' hold RUL, capped), ``rul_p05_h``, ``rul_p95_h``, ``clearance_est_um``
        (particle mean), ``clearance_p05_um``, ``clearance_p95_um``.
    dict or None
        With ``mc_at`` (a step): the Monte-Carlo prediction there (``rul_median_h``,
        ``rul_samples_h``).
    """
    from progpy.state_estimators import ParticleFilter

    from .progpy_model import systematic_resample

    cols = _columns(model, feature_columns)
    g = g.sort_values("step")
    t = g["operating_hours"].to_numpy(dtype=np.float64)
    sp = g["speed_rpm"].to_numpy(dtype=np.float64)
    ld = g["load_nm"].to_numpy(dtype=np.float64)
    z = {o: g[c].to_numpy(dtype=np.float64) for o, c in cols.items()}
    u0 = model.InputContainer({"speed_rpm": sp[0], "load_nm": ld[0]})
    x0 = model.prior_samples(cfg.num_particles, rng, hours=float(t[0]), u=u0)
    filt = ParticleFilter(
        model,
        x0,
        t0=float(t[0]) - 1e-6,
        resample_fcn=systematic_resample(rng),
        measurement_noise=dict(model.parameters["measurement_noise"]),
    )
    rows = []
    mc = None
    steps = g["step"].to_numpy()
    unit = g["unit"].iloc[0]
    prev = float(t[0]) - 1e-6
    for i in range(len(t)):
        ti = max(float(t[i]), prev + 1e-6)  # the failing step may end within 1e-6 h
        u = model.InputContainer({"speed_rpm": sp[i], "load_nm": ld[i]})
        filt.estimate(ti, u, model.OutputContainer({o: z[o][i] for o in z}))
        prev = ti
        p = filt.particles
        rul, _ = model.rul_hold(p, u)
        rul = np.minimum(rul, cfg.max_rul_h)
        c_um = np.asarray(p["clearance"], dtype=np.float64) * 1e6
        q05, q50, q95 = np.percentile(rul, [5, 50, 95])
        rows.append(
            {
                "unit": unit,
                "step": int(steps[i]),
                "operating_hours": float(t[i]),
                "rul_pred_h": float(q50),
                "rul_p05_h": float(q05),
                "rul_p95_h": float(q95),
                "clearance_est_um": float(c_um.mean()),
                "clearance_p05_um": float(np.percentile(c_um, 5)),
                "clearance_p95_um": float(np.percentile(c_um, 95)),
            }
        )
        if mc_at is not None and int(steps[i]) == int(mc_at):
            mc = monte_carlo_rul(model, filt, u, ti, cfg)
    return pd.DataFrame(rows), mc


def monte_carlo_rul(model, filt, u, t_now, cfg: ProgPyConfig) -> dict:
    """ProgPy ``MonteCarlo`` from the filter's particles with the held set-point ``u``:
    per sample the first event's time, as RUL [h] from ``t_now`` (capped)."""
    from progpy.predictors import MonteCarlo

    from .progpy_model import event_dt

    noise = {k: model.parameters[k] for k in ("contamination_noise", "clearance_jitter")} | {
        "multiplier_jitter": model.parameters["multiplier_jitter"]
    }
    for k in noise:  # the prediction follows the expected path from each particle
        model.parameters[k] = 0.0 if k != "contamination_noise" else False
    try:
        pred = MonteCarlo(model).predict(
            filt.x,
            lambda t, x=None: u,
            t0=float(t_now),
            dt=event_dt(model, u, cfg.max_rul_h),
            horizon=float(cfg.max_rul_h),
            save_freq=1e12,
            n_samples=len(filt.x),
            events=["failure"],
        )
    finally:
        for k, v in noise.items():
            model.parameters[k] = v
    toe = []
    for s in pred.time_of_event:
        v = s["failure"]
        toe.append(cfg.max_rul_h if v is None else v - t_now)
    r = np.minimum(np.asarray(toe, dtype=np.float64), cfg.max_rul_h)
    return {"rul_median_h": float(np.median(r)), "rul_samples_h": r}


def progpy_predict(
    frame: pd.DataFrame,
    feature_columns,
    table,
    physics,
    units,
    cfg: ProgPyConfig | None = None,
    *,
    truncation: dict | None = None,
    progress: bool = True,
):
    """The ProgPy baseline on ``units`` of ``frame``.

    Parameters
    ----------
    frame : pandas.DataFrame
        Dataset rows (``unit``, ``step``, ``operating_hours``, ``speed_rpm``, ``load_nm`` and
        the feature columns).
    truncation : dict, optional
        ``{unit: step}``: where to run the Monte-Carlo prediction (the test truncation).

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        Predictions over the full runs, and one per unit at its truncation step
        (``unit``, ``rul_pred_h`` from Monte Carlo; empty without ``truncation``).
    """
    cfg = cfg or ProgPyConfig()
    from tqdm import tqdm

    full, last = [], []
    units = list(units)
    for k in tqdm(units, desc="progpy filter", unit="unit", disable=not progress):
        rng = np.random.default_rng([int(cfg.seed), int(k)])
        model = _model(table, physics, cfg, rng)
        g = frame[frame["unit"] == k]
        at = None if truncation is None else truncation.get(k)
        pf, mc = track_unit(g, model, cfg, rng, feature_columns, mc_at=at)
        full.append(pf)
        if mc is not None:
            last.append({"unit": k, "rul_pred_h": mc["rul_median_h"]})
    cols = ["unit", "rul_pred_h"]
    return pd.concat(full, ignore_index=True), pd.DataFrame(last, columns=cols)


def physics_of_dataset(meta: dict):
    """(table, physics) of a dataset's env (its ``meta.json``): the surrogate table of
    the env id and kwargs the data were generated with (a v1 or v2 env: the model runs
    the env's own degradation law)."""
    import gymnasium as gym

    import envs

    if meta.get("env_id") not in (envs.ENV_ID, envs.ENV_ID_V2):
        raise ValueError(
            f"the ProgPy baseline models {envs.ENV_ID} and {envs.ENV_ID_V2}; the dataset's "
            f"env_id is {meta.get('env_id')!r}"
        )
    kw = {k: v for k, v in dict(meta.get("env_kwargs", {})).items() if k != "max_episode_steps"}
    kw["fidelity"] = "surrogate"
    env = gym.make(meta["env_id"], **kw)
    try:
        e = env.unwrapped
        return e.table, e.physics
    finally:
        env.close()


def config_dict(cfg: ProgPyConfig) -> dict:
    """The config as a JSON-ready dict."""
    return asdict(cfg)
