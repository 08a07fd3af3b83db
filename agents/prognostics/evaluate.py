"""Scoring of RUL predictions on held-out units: the metrics table and the figures.

Conventions of the table (one row per method and test data):

* point metrics (``rmse_h``, ``mae_h``, ``phm08``) at each test unit's truncation point (one
  prediction per unit, C-MAPSS style), against its true RUL (uncapped: a method's cap costs
  it on long-lived units, and the table says so by its ``max_rul_h`` column);
* profile metrics over each test unit's full run (a prediction at every step before failure):
  ``alpha_lambda`` the fraction of units passing (Saxena et al. 2010, lambda a fraction of
  the life from the first prediction, alpha 0.2, lambda 0.5 by default), and
  ``prognostic_horizon_h`` the mean over units (alpha band ``r* +- alpha t_EoL``, staying in
  it); ``cra`` the mean over units of the cumulative relative accuracy;
* ``*_ci95``: percentile bootstrap 95 % intervals over units (2000 resamples, seeded).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from simulator.io import atomic_write_text, write_json

from . import metrics as M

__all__ = [
    "score_method",
    "feature_quality",
    "write_table",
    "plot_rul_profiles",
    "plot_error_vs_life",
    "plot_feature_quality",
    "TABLE_COLUMNS",
]

TABLE_COLUMNS = (
    "method",
    "test_data",
    "n_units",
    "max_rul_h",
    "rmse_h",
    "rmse_ci95",
    "mae_h",
    "phm08",
    "phm08_ci95",
    "alpha_lambda",
    "alpha_lambda_ci95",
    "prognostic_horizon_h",
    "prognostic_horizon_ci95",
    "cra",
)


def _ci(values, stat, rng):
    v = np.asarray(values, dtype=np.float64)
    if v.shape[0] < 2:
        return [float("nan"), float("nan")]
    return list(M.bootstrap_ci(v, stat, rng=rng))


def score_method(
    method: str,
    test_data: str,
    pred_full: pd.DataFrame,
    truth_full: pd.DataFrame,
    pred_last: pd.DataFrame,
    test_rul: pd.DataFrame,
    *,
    max_rul_h: float,
    alpha: float = 0.2,
    lam: float = 0.5,
    seed: int = 0,
):
    """One table row (dict) and the per-unit profile table of a method on test units.

    Parameters
    ----------
    method, test_data : str
        Labels of the row.
    pred_full : pandas.DataFrame
        Predictions over the full runs (``unit``, ``step``, ``operating_hours``,
        ``rul_pred_h``).
    truth_full : pandas.DataFrame
        The full runs (``unit``, ``step``, ``operating_hours``, ``rul_realised_h``).
    pred_last : pandas.DataFrame
        One prediction per unit at its truncation point (``unit``, ``rul_pred_h``).
    test_rul : pandas.DataFrame
        True RUL at the truncation point (``unit``, ``rul_h``).
    max_rul_h : float
        The method's RUL cap [h] (reported).
    alpha, lam : float
        Alpha-lambda settings (lambda as a fraction of life).
    seed : int
        Seed of the bootstrap.
    """
    rng = np.random.default_rng(seed)
    last = pred_last[["unit", "rul_pred_h"]].merge(
        test_rul[["unit", "rul_h"]], on="unit", how="inner"
    )
    if len(last) == 0:
        raise ValueError("no test unit has both a truncation prediction and a true RUL")
    d = last["rul_pred_h"].to_numpy() - last["rul_h"].to_numpy()
    prof = (
        pred_full[["unit", "step", "operating_hours", "rul_pred_h"]]
        .merge(truth_full[["unit", "step", "rul_realised_h"]], on=["unit", "step"], how="inner")
        .sort_values(["unit", "step"])
    )
    per_unit = []
    for unit, g in prof.groupby("unit", sort=True):
        t = g["operating_hours"].to_numpy(dtype=np.float64)
        t_eol = float(t[0] + g["rul_realised_h"].iloc[0])
        keep = t < t_eol
        t, r = t[keep], g["rul_pred_h"].to_numpy(dtype=np.float64)[keep]
        if t.size == 0:
            continue
        try:  # a run too short for a prediction at t_lambda has no alpha-lambda
            al_u = float(M.alpha_lambda(t, r, t_eol, alpha=alpha, lam=lam))
        except ValueError:
            al_u = float("nan")
        per_unit.append(
            {
                "unit": unit,
                "t_eol_h": t_eol,
                "alpha_lambda": al_u,
                "prognostic_horizon_h": M.prognostic_horizon(t, r, t_eol, alpha=alpha),
                "cra": M.cumulative_relative_accuracy(r, t_eol - t),
            }
        )
    pu = pd.DataFrame(per_unit)
    al = pu["alpha_lambda"].dropna().to_numpy() if len(pu) else np.array([])
    al = al if al.size else np.array([np.nan])
    ph = pu["prognostic_horizon_h"].to_numpy() if len(pu) else np.array([np.nan])

    def rmse_stat(e):
        return float(np.sqrt(np.mean(e**2)))

    def phm_stat(e):
        return float(np.sum(np.where(e < 0, np.expm1(-e / 13.0), np.expm1(e / 10.0))))

    row = {
        "method": method,
        "test_data": test_data,
        "n_units": int(len(last)),
        "max_rul_h": float(max_rul_h),
        "rmse_h": M.rmse(last["rul_pred_h"], last["rul_h"]),
        "rmse_ci95": _ci(d, rmse_stat, rng),
        "mae_h": M.mae(last["rul_pred_h"], last["rul_h"]),
        "phm08": M.phm08_score(last["rul_pred_h"], last["rul_h"]),
        "phm08_ci95": _ci(d, phm_stat, rng),
        "alpha_lambda": float(np.mean(al)),
        "alpha_lambda_ci95": _ci(al, np.mean, rng),
        "prognostic_horizon_h": float(np.mean(ph)),
        "prognostic_horizon_ci95": _ci(ph, np.mean, rng),
        "cra": float(pu["cra"].mean()) if len(pu) else float("nan"),
    }
    return row, pu


def feature_quality(frame: pd.DataFrame, columns, units=None) -> pd.DataFrame:
    """Coble & Hines (2009) monotonicity, prognosability and trendability of each feature
    over run-to-failure units (raw feature values, each unit's rows in step order)."""
    df = frame if units is None else frame[frame["unit"].isin(list(units))]
    df = df.sort_values(["unit", "step"])
    groups = [g for _, g in df.groupby("unit", sort=True) if len(g) >= 2]
    rows = []
    for c in columns:
        paths = [g[c].to_numpy(dtype=np.float64) for g in groups]
        rows.append(
            {
                "feature": c,
                "monotonicity": M.monotonicity(paths),
                "prognosability": M.prognosability(paths),
                "trendability": M.trendability(paths) if len(paths) >= 2 else float("nan"),
            }
        )
    return pd.DataFrame(rows)


def _fmt(v):
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write_table(rows, out_dir) -> dict:
    """Write ``metrics.csv``, ``metrics.json`` (a list of rows) and ``metrics.md``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = [c for c in TABLE_COLUMNS if any(c in r for r in rows)]
    write_json(out / "metrics.json", [{c: r.get(c) for c in cols} for r in rows])
    flat = []
    for r in rows:
        f = {}
        for c in cols:
            v = r.get(c)
            if isinstance(v, list | tuple):
                f[f"{c}_lo"], f[f"{c}_hi"] = v
            else:
                f[c] = v
        flat.append(f)
    atomic_write_text(out / "metrics.csv", pd.DataFrame(flat).to_csv(index=False))
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
    atomic_write_text(out / "metrics.md", "\n".join(lines) + "\n")
    return {k: out / f"metrics.{k}" for k in ("csv", "json", "md")}


def plot_rul_profiles(preds: dict, truth_full, path, *, units, alpha=0.2):
    """Predicted against true RUL over life, with the alpha cone, for sample units."""
    import matplotlib.pyplot as plt

    n = len(units)
    fig, axes = plt.subplots(1, n, figsize=(4 * n, 3.4), squeeze=False)
    for ax, u in zip(axes[0], units, strict=True):
        g = truth_full[truth_full["unit"] == u].sort_values("step")
        t = g["operating_hours"].to_numpy()
        r = g["rul_realised_h"].to_numpy()
        ax.plot(t, r, "k-", lw=1.5, label="true RUL")
        ax.fill_between(t, (1 - alpha) * r, (1 + alpha) * r, color="0.85", label=f"alpha={alpha}")
        for name, p in preds.items():
            q = p[p["unit"] == u].sort_values("step")
            ax.plot(q["operating_hours"], q["rul_pred_h"], lw=1, label=name)
        ax.set_title(f"unit {u}")
        ax.set_xlabel("operating hours [h]")
        ax.set_ylabel("RUL [h]")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_error_vs_life(preds: dict, truth_full, path, *, bins=10):
    """Mean RUL error (predicted - true) [h] against life fraction, per method."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    edges = np.linspace(0.0, 1.0, bins + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    for name, p in preds.items():
        m = p[["unit", "step", "operating_hours", "rul_pred_h"]].merge(
            truth_full[["unit", "step", "rul_realised_h"]], on=["unit", "step"]
        )
        life = m["operating_hours"] + m["rul_realised_h"]
        frac = np.where(life > 0, m["operating_hours"] / life, 1.0)
        err = (m["rul_pred_h"] - m["rul_realised_h"]).to_numpy()
        k = np.clip(np.digitize(frac, edges) - 1, 0, bins - 1)
        mean = [err[k == i].mean() if np.any(k == i) else np.nan for i in range(bins)]
        ax.plot(mid, mean, "o-", label=name)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("life fraction [-]")
    ax.set_ylabel("mean RUL error, pred - true [h]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_feature_quality(fq: pd.DataFrame, path):
    """Bars of monotonicity, prognosability and trendability per feature."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(max(6.0, 0.35 * len(fq)), 3.8))
    x = np.arange(len(fq))
    for i, c in enumerate(("monotonicity", "prognosability", "trendability")):
        ax.bar(x + (i - 1) * 0.27, fq[c], width=0.27, label=c)
    ax.set_xticks(x, fq["feature"], rotation=70, fontsize=7)
    ax.set_ylim(0.0, 1.0)
    ax.set_ylabel("Coble & Hines (2009) [-]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
