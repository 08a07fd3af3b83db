"""The held-out evaluation protocol: agents and baselines on fixed units, aggregated.

Seed ranges (reset seeds of the units; every range is disjoint from the others):

=========================  =================================  =========================
range                      use                                constant
=========================  =================================  =========================
``0 ..``                   agents' training envs (``seed + i``, then the envs' own streams)
``10_000 ..``              baseline tuning (training units)   :data:`TRAIN_SEED_START`
``500_000 ..``             validation during training         ``agents.train.EVAL_SEED_START``
``1_000_000 ..``           held-out evaluation units          :data:`HELD_OUT_SEED_START`
``2_000_000 + 10**7 k ..`` a probe-then-commit run's training ``agents.commit.commit_units``
                           units (training seed ``k``)
=========================  =================================  =========================

:func:`run_protocol` tunes the baselines on the training units (always on the surrogate:
``agents.evaluation.baselines``), evaluates every policy on the held-out units with
deterministic actions (``--fidelity full`` runs the full simulator on them; the oracle's
per-unit set-points are then chosen on the surrogate for the same unit seeds), and
aggregates per policy: IQM energy with its stratified bootstrap 95 % CI (runs =
training seeds, tasks = quartiles of the unit's wear coefficient), failure rate, mean
life and return, and for each agent the probability of improvement and the CI of the
IQM energy improvement over ``best_constant``. Outputs (each written atomically):

* ``units.csv``: every policy x run x unit (:data:`agents.evaluation.runner.UNIT_COLUMNS`
  plus ``policy``, ``run_seed``, ``group``);
* ``kpi.csv``, ``kpi.json``, ``kpi.md``: the KPI table, one row per policy;
* ``summary.json``: policy -> ``iqm_energy_kwh``, ``iqm_energy_ci95``, ``failure_rate``,
  ``n_units``, ``n_seeds``, ``fidelity`` (agents also ``improvement_vs_best_constant_ci95``);
* ``baselines.json`` and ``tuning_*.csv``: the tuned baselines and their grids;
* ``protocol.json``: env, seed ranges, settings; ``trajectories/``: a few units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .baselines import ALL_BASELINES, BASELINES, DEFAULT_THRESHOLDS, SetpointGrid

__all__ = [
    "HELD_OUT_SEED_START",
    "TRAIN_SEED_START",
    "FIDELITIES",
    "held_out_seeds",
    "train_seeds",
    "unit_groups",
    "load_runs",
    "run_protocol",
    "check_out_dir",
]

#: First reset seed of the held-out evaluation units.
HELD_OUT_SEED_START = 1_000_000
#: First reset seed of the baseline-tuning (training) units.
TRAIN_SEED_START = 10_000
#: Fidelities of the evaluation env.
FIDELITIES = ("surrogate", "full")
#: Unit parameter whose quartiles are the bootstrap's tasks (``info["unit"]``).
GROUP_KEY = "wear_multiplier"
N_GROUPS = 4

KPI_COLUMNS = (
    "policy",
    "kind",
    "fidelity",
    "n_seeds",
    "n_units",
    "iqm_energy_kwh",
    "iqm_energy_ci95_low",
    "iqm_energy_ci95_high",
    "mean_energy_kwh",
    "failure_rate",
    "mean_life_h",
    "mean_return_kwh",
    "iqm_return_kwh",
    "improvement_vs_best_constant_kwh",
    "improvement_ci95_low",
    "improvement_ci95_high",
    "poi_vs_best_constant",
    "poi_ci95_low",
    "poi_ci95_high",
)


def held_out_seeds(n_units: int) -> list[int]:
    """Reset seeds of the first ``n_units`` held-out units."""
    return list(range(HELD_OUT_SEED_START, HELD_OUT_SEED_START + int(n_units)))


def train_seeds(n_units: int) -> list[int]:
    """Reset seeds of the first ``n_units`` baseline-tuning units."""
    return list(range(TRAIN_SEED_START, TRAIN_SEED_START + int(n_units)))


def unit_groups(env_id, env_kwargs, seeds, n_groups: int = N_GROUPS) -> np.ndarray:
    """Task label of each unit: the rank quantile (0 .. n_groups - 1) of its wear
    coefficient ``info["unit"]["wear_multiplier"]`` at reset (a surrogate env: the unit
    draw does not depend on fidelity). One group if the env's ``info`` has no ``unit``."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)

    kw = {**dict(env_kwargs or {}), "fidelity": "surrogate"}
    env = gym.make(env_id, **kw)
    try:
        vals = []
        for s in seeds:
            _, info = env.reset(seed=int(s))
            unit = info.get("unit")
            if not isinstance(unit, Mapping) or GROUP_KEY not in unit:
                return np.zeros(len(seeds), dtype=np.int64)
            vals.append(float(unit[GROUP_KEY]))
    finally:
        env.close()
    order = np.argsort(np.asarray(vals), kind="stable")
    g = np.empty(len(seeds), dtype=np.int64)
    g[order] = (np.arange(len(seeds)) * n_groups) // len(seeds)
    return g


def load_runs(run_dirs: Sequence) -> dict[str, list[dict]]:
    """Run folders of ``agents.train.train`` grouped by agent name (the config's
    ``algo``): ``{name: [{"dir", "seed", "config"}, ...]}``, seeds in order."""
    from agents.train import _read_config

    out: dict[str, list[dict]] = {}
    for d in run_dirs:
        cfg = _read_config(d)
        out.setdefault(str(cfg["algo"]), []).append(
            {"dir": Path(d), "seed": int(cfg["seed"]), "config": cfg}
        )
    for name, runs in out.items():
        runs.sort(key=lambda r: r["seed"])
        seeds = [r["seed"] for r in runs]
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"runs of {name!r} repeat a training seed: {seeds}")
    return out


def check_out_dir(out_dir) -> Path:
    """Make ``out_dir`` (and check it is writable) before any long work."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out={str(out)!r} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    probe = out / ".write-probe"
    try:
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ValueError(f"out={str(out)!r} is not writable: {exc}") from None
    return out


def _aggregate(name, kind, fidelity, scores, groups, ref, rng, n_boot, long):
    """KPI row of one policy; ``scores`` (n_seeds, n_units) energies [kWh]."""
    from .stats import iqm, iqm_ci, iqm_difference_ci, poi_ci

    point, (lo, hi) = iqm_ci(scores, groups, rng=rng, n_boot=n_boot)
    row = {
        "policy": name,
        "kind": kind,
        "fidelity": fidelity,
        "n_seeds": int(scores.shape[0]),
        "n_units": int(scores.shape[1]),
        "iqm_energy_kwh": point,
        "iqm_energy_ci95_low": lo,
        "iqm_energy_ci95_high": hi,
        "mean_energy_kwh": float(scores.mean()),
        "failure_rate": float(long["failed"].mean()),
        "mean_life_h": float(long["life_h"].mean()),
        "mean_return_kwh": float(long["return_kwh"].mean()),
        "iqm_return_kwh": iqm(long["return_kwh"].to_numpy()),
    }
    for k in KPI_COLUMNS[13:]:
        row[k] = math.nan
    if ref is not None and name != "best_constant":
        d, (dlo, dhi) = iqm_difference_ci(scores, ref, groups, rng=rng, n_boot=n_boot)
        p, (plo, phi) = poi_ci(scores, ref, groups, rng=rng, n_boot=n_boot)
        row.update(
            {
                "improvement_vs_best_constant_kwh": d,
                "improvement_ci95_low": dlo,
                "improvement_ci95_high": dhi,
                "poi_vs_best_constant": p,
                "poi_ci95_low": plo,
                "poi_ci95_high": phi,
            }
        )
    return row


def _markdown(df) -> str:
    cols = [
        ("policy", "policy", "{}"),
        ("n_seeds", "seeds", "{}"),
        ("n_units", "units", "{}"),
        ("iqm_energy_kwh", "IQM energy [kWh]", "{:.0f}"),
        ("iqm_energy_ci95_low", "95 % CI", None),
        ("failure_rate", "failure rate", "{:.2f}"),
        ("mean_life_h", "mean life [h]", "{:.0f}"),
        ("mean_return_kwh", "mean return [kWh]", "{:.0f}"),
        ("improvement_vs_best_constant_kwh", "IQM gain vs best constant [kWh] (95 % CI)", None),
        ("poi_vs_best_constant", "P(improvement)", None),
    ]
    head = "| " + " | ".join(c[1] for c in cols) + " |"
    sep = "|" + "|".join("---" for _ in cols) + "|"
    lines = [head, sep]
    for r in df.to_dict("records"):
        cells = []
        for key, _, fmt in cols:
            if key == "iqm_energy_ci95_low":
                cells.append(f"[{r['iqm_energy_ci95_low']:.0f}, {r['iqm_energy_ci95_high']:.0f}]")
            elif key == "improvement_vs_best_constant_kwh":
                v = r[key]
                cells.append(
                    "-"
                    if not np.isfinite(v)
                    else f"{v:+.0f} [{r['improvement_ci95_low']:+.0f}, "
                    f"{r['improvement_ci95_high']:+.0f}]"
                )
            elif key == "poi_vs_best_constant":
                v = r[key]
                cells.append(
                    "-"
                    if not np.isfinite(v)
                    else f"{v:.2f} [{r['poi_ci95_low']:.2f}, {r['poi_ci95_high']:.2f}]"
                )
            else:
                cells.append(fmt.format(r[key]))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _summary(df) -> dict:
    out = {}
    for r in df.to_dict("records"):
        s = {
            "iqm_energy_kwh": r["iqm_energy_kwh"],
            "iqm_energy_ci95": [r["iqm_energy_ci95_low"], r["iqm_energy_ci95_high"]],
            "failure_rate": r["failure_rate"],
            "n_units": r["n_units"],
            "n_seeds": r["n_seeds"],
            "fidelity": r["fidelity"],
            "mean_energy_kwh": r["mean_energy_kwh"],
            "mean_life_h": r["mean_life_h"],
            "mean_return_kwh": r["mean_return_kwh"],
        }
        if r["kind"] == "agent":
            s["improvement_vs_best_constant_ci95"] = [
                r["improvement_ci95_low"],
                r["improvement_ci95_high"],
            ]
            s["improvement_vs_best_constant_kwh"] = r["improvement_vs_best_constant_kwh"]
            s["poi_vs_best_constant"] = r["poi_vs_best_constant"]
            s["poi_vs_best_constant_ci95"] = [r["poi_ci95_low"], r["poi_ci95_high"]]
        out[r["policy"]] = s
    return out


def run_protocol(
    runs: Sequence = (),
    baselines: Sequence[str] = BASELINES,
    *,
    n_units: int = 100,
    out_dir,
    fidelity: str = "surrogate",
    env_id: str | None = None,
    env_kwargs: Mapping | None = None,
    n_train_units: int = 100,
    grid: SetpointGrid | None = None,
    thresholds: Sequence[float] = DEFAULT_THRESHOLDS,
    threshold_grid: SetpointGrid | None = None,
    n_trajectories: int = 3,
    n_boot: int = 2000,
    seed: int = 0,
    progress: bool = False,
    figures: bool = True,
) -> dict:
    """Evaluate trained agents and baselines on the held-out units; write the tables.

    Parameters
    ----------
    runs : sequence of path-like
        Run folders of :func:`agents.train.train` (grouped by algorithm; each folder is
        one training seed).
    baselines : sequence of str
        Names of :data:`agents.evaluation.baselines.ALL_BASELINES` (default the four of
        ``BASELINES``). The improvement and probability of improvement need
        ``best_constant``; ``ae_binned`` (the AE rule, tuned on the training units with
        the best constant as its probe, 4 steps: ``tune_ae_binned``) needs it too and
        ``obs_mode="features+ae"``.
    n_units : int
        Held-out units, seeds from :data:`HELD_OUT_SEED_START` (>= 1; the protocol's
        results use >= 100 on the surrogate, >= 20 with ``fidelity="full"``).
    out_dir : path-like
        Output folder (created, checked writable first).
    fidelity : str
        ``"surrogate"`` or ``"full"`` (the evaluation env's; tuning is on the surrogate).
    env_id : str, optional
        Default: the first run's, else :data:`agents.evaluation.runner.DEFAULT_ENV_ID`.
    env_kwargs : mapping, optional
        Merged over the first run's ``env_kwargs`` (``fidelity`` is set from
        ``fidelity``).
    n_train_units : int
        Baseline-tuning units, seeds from :data:`TRAIN_SEED_START`.
    grid : SetpointGrid, optional
        Constant set-points of best constant and oracle (default 5 x 5).
    thresholds, threshold_grid :
        Tuning grid of the threshold rule (default :data:`DEFAULT_THRESHOLDS`, 3 x 3).
    n_trajectories : int
        Held-out units whose trajectories are recorded and plotted.
    n_boot : int
        Bootstrap replicates.
    seed : int
        Seed of the bootstrap and of the random baseline.
    progress : bool
        tqdm bars.
    figures : bool
        Write the figures.

    Returns
    -------
    dict
        The ``summary.json`` mapping.
    """
    import pandas as pd

    from simulator._validation import check_choice, check_range
    from simulator.io import atomic_write_text, write_dataframe_csv, write_json

    from .baselines import UniformRandom, oracle, tune_best_constant, tune_threshold
    from .runner import DEFAULT_ENV_ID, UnitRunner

    check_choice("fidelity", fidelity, FIDELITIES)
    for b in baselines:
        check_choice("baselines", b, ALL_BASELINES)
    if "ae_binned" in baselines and "best_constant" not in baselines:
        raise ValueError("baselines: ae_binned probes at the best constant: add best_constant")
    n_units = int(check_range("n_units", n_units, 1, 10**6))
    n_train_units = int(check_range("n_train_units", n_train_units, 1, 10**6))
    n_trajectories = int(check_range("n_trajectories", n_trajectories, 0, n_units))
    seed = int(check_range("seed", seed, 0, 2**31 - 1))
    out = check_out_dir(out_dir)
    agents = load_runs(runs)
    if not agents and not baselines:
        raise ValueError("nothing to evaluate: give runs and/or baselines")
    first = next(iter(agents.values()))[0]["config"] if agents else None
    env_id = env_id or (first["env_id"] if first else DEFAULT_ENV_ID)
    kw = dict((first or {}).get("env_kwargs") or {}) if first else {}
    kw.update(dict(env_kwargs or {}))
    kw["fidelity"] = fidelity
    sur_kw = {**kw, "fidelity": "surrogate"}
    for rs in agents.values():
        for r in rs:
            if r["config"]["env_id"] != env_id:
                print(
                    f"note: run {r['dir']} was trained on {r['config']['env_id']!r}; "
                    f"evaluated on {env_id!r}"
                )

    held = held_out_seeds(n_units)
    traj_seeds = held[:n_trajectories]
    groups = unit_groups(env_id, kw, held)
    rng = np.random.default_rng([seed, 15])
    sur = UnitRunner(env_id, sur_kw)
    ev = UnitRunner(env_id, kw) if fidelity != "surrogate" else sur
    frames, trajs, tuned = [], {}, {}

    def record(name, run_seed, pol):
        df, tr = ev.run(held, pol, trajectory_seeds=traj_seeds, progress=progress)
        df.insert(0, "run_seed", run_seed)
        df.insert(0, "policy", name)
        df["group"] = groups
        frames.append(df)
        for u, t in tr.items():
            trajs[(name, run_seed, u)] = t

    try:
        # ---- baselines, tuned on training units (surrogate)
        tr_seeds = train_seeds(n_train_units)
        if "best_constant" in baselines:
            pol, table = tune_best_constant(sur, tr_seeds, grid, progress=progress)
            write_dataframe_csv(out / "tuning_best_constant.csv", table)
            tuned["best_constant"] = {"speed_rpm": pol.speed_rpm, "load_nm": pol.load_nm}
            record("best_constant", 0, pol)
        if "threshold" in baselines:
            extra = ()
            if "best_constant" in tuned:
                # derating from the best constant to every lower-power point of the grid
                bc = (tuned["best_constant"]["speed_rpm"], tuned["best_constant"]["load_nm"])
                extra = [
                    (bc, p) for p in (grid or SetpointGrid()).points(sur.physics)
                    if p[0] * p[1] < bc[0] * bc[1]
                ]
            pol, table = tune_threshold(
                sur,
                tr_seeds,
                thresholds=thresholds,
                setpoint_grid=threshold_grid,
                extra_pairs=extra,
                progress=progress,
            )
            write_dataframe_csv(out / "tuning_threshold.csv", table)
            tuned["threshold"] = {
                "threshold": pol.threshold,
                "before": {"speed_rpm": pol.before[0], "load_nm": pol.before[1]},
                "after": {"speed_rpm": pol.after[0], "load_nm": pol.after[1]},
                "latch": pol.latch,
            }
            record("threshold", 0, pol)
        if "oracle" in baselines:
            pol, long = oracle(sur, held, grid, progress=progress)
            write_dataframe_csv(out / "tuning_oracle.csv", long)
            tuned["oracle"] = {
                "setpoints": {str(k): list(v) for k, v in pol.setpoints.items()},
                "chosen_on": "surrogate",
            }
            record("oracle", 0, pol)
        if "ae_binned" in baselines:
            from .baselines import tune_ae_binned

            bc = (tuned["best_constant"]["speed_rpm"], tuned["best_constant"]["load_nm"])
            pol, rec = tune_ae_binned(sur, tr_seeds, bc, grid=grid, progress=progress)
            write_json(out / "tuning_ae_binned.json", rec)
            tuned["ae_binned"] = {
                "probe": rec["probe"],
                "probe_steps": rec["probe_steps"],
                "n_bins": rec["n_bins"],
                "edges_db": rec["edges_db"],
                "bin_setpoints": rec["bin_setpoints"],
            }
            record("ae_binned", 0, pol)
        if "random" in baselines:
            tuned["random"] = {"seed": seed}
            record("random", 0, UniformRandom(seed))
        # ---- agents
        from agents.train import load_agent

        for name, rs in agents.items():
            for r in rs:
                agent, _, _ = load_agent(r["dir"], env=ev.single_env())
                record(name, r["seed"], agent.batched(name=name))
    finally:
        sur.close()
        if ev is not sur:
            ev.close()

    units = pd.concat(frames, ignore_index=True)
    write_dataframe_csv(out / "units.csv", units)
    ref = None
    if "best_constant" in baselines:
        ref = units[units.policy == "best_constant"].sort_values("unit_seed")
        ref = ref["energy_kwh"].to_numpy()[None, :]
    rows = []
    order = [b for b in ALL_BASELINES if b in baselines] + list(agents)
    for name in order:
        sub = units[units.policy == name]
        piv = sub.pivot(index="run_seed", columns="unit_seed", values="energy_kwh")
        piv = piv.reindex(columns=held)
        kind = "agent" if name in agents else "baseline"
        rows.append(_aggregate(name, kind, fidelity, piv.to_numpy(), groups, ref, rng, n_boot, sub))
    kpi = pd.DataFrame(rows, columns=list(KPI_COLUMNS))
    write_dataframe_csv(out / "kpi.csv", kpi)
    write_json(out / "kpi.json", kpi.to_dict("records"))
    atomic_write_text(out / "kpi.md", _markdown(kpi))
    summary = _summary(kpi)
    write_json(out / "summary.json", summary)
    write_json(out / "baselines.json", tuned)
    from agents.train import _versions

    write_json(
        out / "protocol.json",
        {
            "env_id": env_id,
            "env_kwargs": kw,
            "fidelity": fidelity,
            "held_out_seeds": [held[0], held[-1]],
            "n_units": n_units,
            "baseline_tuning_seeds": [tr_seeds[0], tr_seeds[-1]],
            "baseline_tuning_fidelity": "surrogate",
            "tasks": f"{N_GROUPS} quantile groups of info['unit']['{GROUP_KEY}']",
            "n_boot": n_boot,
            "bootstrap_seed": [seed, 15],
            "grid": {
                "n_speed": (grid or SetpointGrid()).n_speed,
                "n_load": (grid or SetpointGrid()).n_load,
            },
            "runs": {n: [str(r["dir"]) for r in rs] for n, rs in agents.items()},
            "deterministic_actions": True,
            "versions": _versions(),
        },
    )
    tdir = out / "trajectories"
    if trajs:
        tdir.mkdir(exist_ok=True)
        for (name, rs, u), t in trajs.items():
            write_dataframe_csv(tdir / f"{name}_seed{rs}_unit{u}.csv", t)
    if figures:
        from . import figures as fig

        fig.write_all(out, units, agents, summary, trajs)
    return summary
