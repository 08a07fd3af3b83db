"""Figures of the evaluation protocol.

* :func:`plot_unit_scatter`: per held-out unit, an agent's energy (mean over its
  training seeds) against a baseline's (``best_constant``), with the line of equality;
* :func:`plot_learning_curves`: each agent's deterministic validation energy against
  timesteps, one thin line per training seed and their mean (from ``evaluations.csv``
  of ``agents.train.train(eval_freq=...)``; without it, the rolling mean of the training
  episodes' energy in ``episodes.csv``), with the baselines' IQM as horizontal lines;
* :func:`plot_unit_trajectories`: for one unit, the set-points (speed, load), the knock
  indicator ``knock_ratio`` and the clearance against operating hours, one line per
  policy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = [
    "plot_unit_scatter",
    "plot_learning_curves",
    "plot_unit_trajectories",
    "learning_curve",
    "write_all",
]


def plot_unit_scatter(units, agent, baseline="best_constant", path=None):
    """Per-unit energy [kWh] of ``agent`` (mean over seeds) against ``baseline``."""
    from simulator.plotting import _plt, save_figure

    plt = _plt()
    a = units[units.policy == agent].groupby("unit_seed")["energy_kwh"].mean()
    b = units[units.policy == baseline].set_index("unit_seed")["energy_kwh"].reindex(a.index)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.scatter(b, a, s=12, alpha=0.7)
    hi = float(np.nanmax([a.max(), b.max()])) * 1.05
    ax.plot([0, hi], [0, hi], color="0.4", lw=0.8, ls="--", label="equal")
    better = float(np.mean(a.to_numpy() > b.to_numpy()))
    ax.set_xlabel(f"{baseline} energy [kWh]")
    ax.set_ylabel(f"{agent} energy (mean over seeds) [kWh]")
    ax.set_title(f"{agent} vs {baseline}: above the line on {better:.0%} of units", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def learning_curve(run_dir, window: int = 50):
    """``(timesteps, energy_kwh, source)`` of one run: the periodic deterministic
    evaluation if the run has ``evaluations.csv``, else the rolling mean (``window``
    episodes) of the training episodes' energy."""
    import pandas as pd

    d = Path(run_dir)
    ev = d / "evaluations.csv"
    if ev.is_file():
        df = pd.read_csv(ev)
        return df["timesteps"].to_numpy(), df["energy_kwh_mean"].to_numpy(), "evaluation"
    ep = pd.read_csv(d / "episodes.csv")
    e = ep["energy_kwh"].rolling(window, min_periods=1).mean()
    return ep["timesteps"].to_numpy(), e.to_numpy(), "training episodes"


def plot_learning_curves(agents, summary=None, path=None):
    """Learning curves of every agent over its training seeds.

    Parameters
    ----------
    agents : mapping
        ``{name: [{"dir", "seed", ...}, ...]}`` of :func:`.protocol.load_runs`.
    summary : mapping, optional
        ``summary.json``: the baselines' IQM energy is drawn as horizontal lines.
    """
    from simulator.plotting import _plt, save_figure

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    sources = set()
    for k, (name, runs) in enumerate(agents.items()):
        color = f"C{k}"
        curves = []
        for r in runs:
            t, e, src = learning_curve(r["dir"])
            sources.add(src)
            ax.plot(t, e, color=color, lw=0.6, alpha=0.4)
            curves.append((t, e))
        grid = np.unique(np.concatenate([c[0] for c in curves]))
        if grid.size:
            mean = np.mean([np.interp(grid, t, e) for t, e in curves if t.size], axis=0)
            ax.plot(grid, mean, color=color, lw=1.8, label=f"{name} ({len(runs)} seeds)")
    from .baselines import ALL_BASELINES

    for j, b in enumerate(ALL_BASELINES):
        if summary and b in summary:
            ax.axhline(
                summary[b]["iqm_energy_kwh"],
                color=f"C{len(agents) + j}",
                ls="--",
                lw=0.9,
                label=f"{b} (held-out IQM)",
            )
    ax.set_xlabel("training timesteps")
    ax.set_ylabel("energy delivered per unit [kWh]")
    ax.set_title("learning curves: " + ", ".join(sorted(sources)), fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_unit_trajectories(trajs, unit_seed, path=None):
    """Set-points, knock indicator and clearance against hours on one unit.

    Parameters
    ----------
    trajs : mapping
        ``{(policy, run_seed, unit_seed): DataFrame}`` (``runner.TRAJECTORY_COLUMNS``);
        the first run seed of each policy on ``unit_seed`` is drawn.
    """
    from simulator.plotting import _plt, save_figure

    plt = _plt()
    fig, axs = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    seen = set()
    k = 0
    for (name, _rs, u), df in sorted(trajs.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        if u != unit_seed or name in seen:
            continue
        seen.add(name)
        c = f"C{k}"
        k += 1
        h = df["operating_hours"].to_numpy()
        axs[0].plot(h[1:], df["speed_rpm"].to_numpy()[1:], color=c, lw=1.0, label=name)
        axs[1].plot(h[1:], df["load_nm"].to_numpy()[1:], color=c, lw=1.0)
        axs[2].plot(h, df["knock_ratio"], color=c, lw=0.7)
        axs[3].plot(h, df["clearance_um"], color=c, lw=1.2)
    axs[0].set_ylabel("speed set-point [rpm]")
    axs[1].set_ylabel("load set-point [N m]")
    axs[2].set_ylabel("knock_ratio [-]")
    axs[3].set_ylabel("clearance [um]")
    axs[3].set_xlabel("operating hours [h]")
    axs[0].legend(fontsize=7, loc="best")
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(f"held-out unit {unit_seed}", fontsize=10)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def write_all(out_dir, units, agents, summary, trajs) -> list[Path]:
    """Every figure of the protocol into ``out_dir/figures``; returns the paths."""
    from simulator.plotting import _plt

    plt = _plt()
    d = Path(out_dir) / "figures"
    d.mkdir(parents=True, exist_ok=True)
    paths = []
    pols = set(units.policy)
    for name in agents:
        if "best_constant" in pols:
            p = d / f"scatter_{name}_vs_best_constant.png"
            plt.close(plot_unit_scatter(units, name, "best_constant", p))
            paths.append(p)
    if agents:
        p = d / "learning_curves.png"
        plt.close(plot_learning_curves(agents, summary, p))
        paths.append(p)
    for u in sorted({k[2] for k in trajs}):
        p = d / f"trajectories_unit{u}.png"
        plt.close(plot_unit_trajectories(trajs, u, p))
        paths.append(p)
    return paths
