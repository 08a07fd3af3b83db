"""The decision problem of an env, measured: episode lengths and the value of knowing the unit.

Two measurements (issue 10's "the decision problem stays real"), both on the surrogate:

* :func:`episode_lengths`: for each of a few policies (by default ``random``, the
  ``harsh`` hold at the highest speed and load, the ``gentle`` hold at the lowest) on a
  list of units, the episode length in steps and service hours (median and quartiles),
  the share of units that reach the time limit (truncated, not failed), the failure
  modes, and the mean energy and return.
* :func:`constant_value_of_information`: every constant set-point of a speed x load grid
  (default 5 x 5 over the env's ranges) on every unit of a list. The *best population
  constant* is the grid point with the highest mean over the units (by return, and
  separately by energy); the *oracle* takes, for each unit, the grid point that is best
  on that unit (it knows the unit; ties to the first in grid order). Their relative gap,
  ``oracle / best constant - 1``, of the mean energy and of the mean return, is the value
  of knowing the unit that an agent observing it could at most capture with a constant
  schedule; issue 10 asks for at least 10 % on v1 (v0 gave 64 % in energy).

Both selections use the same units (the oracle is in-sample by definition; the
population constant is in-sample too, so the gap is not inflated by a held-out shift).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .baselines import ConstantSetpoint, SetpointGrid, UniformRandom, _grid_table

__all__ = ["episode_lengths", "constant_value_of_information", "LENGTH_POLICIES"]

#: Policies of :func:`episode_lengths`.
LENGTH_POLICIES = ("random", "harsh", "gentle")


def _length_policy(name, physics, seed):
    if name == "random":
        return UniformRandom(seed)
    if name == "harsh":
        return ConstantSetpoint(physics.speed_range_rpm[1], physics.load_range_nm[1], "harsh")
    if name == "gentle":
        return ConstantSetpoint(physics.speed_range_rpm[0], physics.load_range_nm[0], "gentle")
    raise ValueError(f"policy={name!r} is not allowed; choose one of {list(LENGTH_POLICIES)}")


def _quartiles(x) -> dict:
    q = np.quantile(np.asarray(x, dtype=float), [0.25, 0.5, 0.75])
    return {"q25": float(q[0]), "median": float(q[1]), "q75": float(q[2])}


def episode_lengths(
    runner, unit_seeds: Sequence[int], policies=LENGTH_POLICIES, *, seed=0, progress=False
) -> dict:
    """Episode lengths of ``policies`` on ``unit_seeds``.

    Parameters
    ----------
    runner : agents.evaluation.runner.UnitRunner
        The env configuration (its ``TimeLimit`` is the registration's unless its
        kwargs set ``max_episode_steps``).
    unit_seeds : sequence of int
        Reset seeds of the units.
    policies : sequence of str
        Names of :data:`LENGTH_POLICIES`.
    seed : int
        Seed of the random policy (unit ``s`` draws from ``default_rng([seed, s])``).

    Returns
    -------
    dict
        ``{policy: {"steps": quartiles, "hours": quartiles [h], "share_time_limit",
        "failure_rate", "failure_modes": {mode: count}, "mean_energy_kwh",
        "mean_return_kwh", "n_units"}}``, quartiles as ``{"q25", "median", "q75"}``.
    """
    ph = runner.physics
    out = {}
    for name in policies:
        df, _ = runner.run(unit_seeds, _length_policy(name, ph, seed), progress=progress)
        modes = df["failure"].value_counts().sort_index()
        out[name] = {
            "steps": _quartiles(df["steps"]),
            "hours": _quartiles(df["life_h"]),
            "share_time_limit": float((~df["failed"]).mean()),
            "failure_rate": float(df["failed"].mean()),
            "failure_modes": {str(k): int(v) for k, v in modes.items()},
            "mean_energy_kwh": float(df["energy_kwh"].mean()),
            "mean_return_kwh": float(df["return_kwh"].mean()),
            "n_units": int(len(df)),
        }
    return out


def _selection(long, key):
    """Best population constant and per-unit oracle by the column ``key``."""
    grid = (
        long.groupby(["speed_rpm", "load_nm"], sort=False)
        .agg(
            energy_kwh=("energy_kwh", "mean"),
            return_kwh=("return_kwh", "mean"),
            failure_rate=("failed", "mean"),
            life_h=("life_h", "mean"),
        )
        .reset_index()
    )
    b = grid.loc[grid[key].idxmax()]  # first maximum in grid order
    best = {
        "speed_rpm": float(b["speed_rpm"]),
        "load_nm": float(b["load_nm"]),
        "mean_energy_kwh": float(b["energy_kwh"]),
        "mean_return_kwh": float(b["return_kwh"]),
        "failure_rate": float(b["failure_rate"]),
        "mean_life_h": float(b["life_h"]),
    }
    per_unit = long.loc[long.groupby("unit_seed", sort=False)[key].idxmax()]
    counts = per_unit.groupby(["speed_rpm", "load_nm"]).size().sort_values(ascending=False)
    orc = {
        "mean_energy_kwh": float(per_unit["energy_kwh"].mean()),
        "mean_return_kwh": float(per_unit["return_kwh"].mean()),
        "failure_rate": float(per_unit["failed"].mean()),
        "mean_life_h": float(per_unit["life_h"].mean()),
        "setpoints": [
            {"speed_rpm": float(s), "load_nm": float(ld), "units": int(n)}
            for (s, ld), n in counts.items()
        ],
    }
    col = "mean_energy_kwh" if key == "energy_kwh" else "mean_return_kwh"
    gain = orc[col] / best[col] - 1.0 if best[col] > 0 else float("nan")
    return grid, best, orc, gain


def constant_value_of_information(
    runner, unit_seeds: Sequence[int], grid: SetpointGrid | None = None, *, progress=False
):
    """The best population constant set-point and the per-unit best constant (oracle).

    Parameters
    ----------
    runner : agents.evaluation.runner.UnitRunner
    unit_seeds : sequence of int
        The unit population (reset seeds).
    grid : SetpointGrid, optional
        Default 5 x 5 over the env's ranges.

    Returns
    -------
    (dict, pandas.DataFrame, pandas.DataFrame)
        The summary ``{"by_return": {...}, "by_energy": {...}, "n_units", "grid"}``,
        where each selection holds ``best_constant`` (set-point and its mean KPIs),
        ``oracle`` (mean KPIs and the set-points chosen, with unit counts),
        ``gain`` (``oracle / best constant - 1`` of the selection's criterion),
        ``energy_gain`` and ``return_gain`` (both relative, of that selection's pair);
        the grid's mean KPIs per set-point; and the long table of every set-point on
        every unit.
    """
    grid = grid or SetpointGrid()
    long = _grid_table(runner, unit_seeds, grid.points(runner.physics), progress, "grid")
    out = {"n_units": len(unit_seeds), "grid": [grid.n_speed, grid.n_load]}
    table = None
    for key, name in (("return_kwh", "by_return"), ("energy_kwh", "by_energy")):
        table, best, orc, gain = _selection(long, key)
        out[name] = {
            "best_constant": best,
            "oracle": orc,
            "gain": gain,
            "energy_gain": orc["mean_energy_kwh"] / best["mean_energy_kwh"] - 1.0,
            "return_gain": orc["mean_return_kwh"] / best["mean_return_kwh"] - 1.0,
        }
    return out, table, long
