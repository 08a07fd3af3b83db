"""Figures of the 27-condition study (see :mod:`simulator.study.paper`)."""

from __future__ import annotations

import os

import numpy as np

from simulator.plotting import _plt, mark_dead_centres, save_figure
from simulator.study.conditions import CONDITIONS, PAPER_TABLE3, PAPER_U_MAX

__all__ = [
    "write_figures",
]


def _no(speed, load, c_um):
    for no, s, l, c in CONDITIONS:
        if (s, l, c) == (speed, load, c_um):
            return no
    raise KeyError((speed, load, c_um))


def _tr(results, preset, speed, load, c_um):
    return results[(preset, _no(speed, load, c_um))][1]


def write_figures(out_dir, presets, results) -> dict:
    """Figures equivalent to the seed's Figs 1, 6-12, plus the knock indicator."""
    plt = _plt()
    figs = {}
    for preset in presets:
        tag = f"_{preset}"

        def tr(s, l, c, preset=preset):
            return _tr(results, preset, s, l, c)

        # Fig 1: cylinder pressure for the three loads
        fig, ax = plt.subplots(figsize=(8, 4))
        for load in (50, 80, 110):
            t = tr(3000, load, 100)
            deg = np.degrees(t["pressure_theta"])
            d = np.where(deg >= 360, deg - 720, deg)
            o = np.argsort(d)
            ax.plot(d[o], t["pressure_p"][o] / 1e5, label=f"{load} N m")
        ax.set_xlabel("crank angle from firing TDC [deg]")
        ax.set_ylabel("cylinder pressure [bar]")
        ax.set_title(f"Fig 1 equivalent: cylinder pressure at 3000 rpm ({preset} preset)")
        ax.set_xlim(-360, 360)
        ax.legend()
        ax.grid(alpha=0.3)
        figs[f"fig01{tag}"] = _save(fig, out_dir, f"fig01_pressure{tag}.png")

        # Figs 6, 9, 10: resultant force against speed, load, clearance
        for num, title, cases, lab in (
            (
                "06",
                "speed (80 N m, 200 um)",
                [(s, 80, 200) for s in (1500, 2000, 3000)],
                lambda s, l, c: f"{s} rpm",
            ),
            (
                "09",
                "load (3000 rpm, 200 um)",
                [(3000, l, 200) for l in (50, 80, 110)],
                lambda s, l, c: f"{l} N m",
            ),
            (
                "10",
                "clearance (3000 rpm, 110 N m)",
                [(3000, 110, c) for c in (100, 200, 400)],
                lambda s, l, c: f"c = {c} um",
            ),
        ):
            fig, axs = plt.subplots(len(cases), 1, figsize=(8, 7), sharex=True)
            for ax, (s, l, c) in zip(axs, cases, strict=True):
                t = tr(s, l, c)
                ax.plot(t["crank_deg"], t["force"] / 1e3, lw=0.9)
                ax.set_ylabel("|F| [kN]")
                ax.set_title(lab(s, l, c), fontsize=9, loc="left")
                mark_dead_centres(ax)
                ax.grid(alpha=0.3)
            axs[-1].set_xlabel("crank angle [deg]")
            axs[-1].set_xlim(0, 720)
            fig.suptitle(f"Fig {int(num)} equivalent: bearing force against {title} ({preset})")
            fig.tight_layout()
            figs[f"fig{num}{tag}"] = _save(
                fig, out_dir, f"fig{num}_force_{title.split()[0]}{tag}.png"
            )

        # Figs 7 and 8: film thickness, normal and sliding velocity
        for num, speed in (("07", 3000), ("08", 2000)):
            t = tr(speed, 80, 200)
            fig, axs = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
            axs[0].semilogy(t["crank_deg"], np.maximum(t["hmin"], 1e-9) * 1e6)
            axs[0].axhline(1.0, color="k", ls="--", lw=0.8, label="1 um")
            axs[0].set_ylabel("h_min [um]")
            axs[0].legend(fontsize=8)
            axs[1].plot(t["crank_deg"], t["normal_velocity"])
            axs[1].set_ylabel("V [m/s]")
            axs[2].plot(t["crank_deg"], t["sliding_velocity"])
            axs[2].axhline(PAPER_U_MAX[speed], color="C3", ls=":", label="paper's U max")
            axs[2].set_ylabel("U [m/s]")
            axs[2].legend(fontsize=8)
            axs[2].set_xlabel("crank angle [deg]")
            axs[2].set_xlim(0, 720)
            for ax in axs:
                mark_dead_centres(ax)
                ax.grid(alpha=0.3)
            fig.suptitle(f"Fig {int(num)} equivalent: {speed} rpm / 80 N m / 200 um ({preset})")
            fig.tight_layout()
            figs[f"fig{num}{tag}"] = _save(fig, out_dir, f"fig{num}_film_velocity_{speed}{tag}.png")

        # Fig 11: wear rate and film thickness, 3000 / 110 / 400
        t = tr(3000, 110, 400)
        fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        axs[0].plot(t["crank_deg"], t["rate_paper"] * 1e9, label="paper rule (eq 28, h < 1 um)")
        axs[0].plot(t["crank_deg"], t["rate_mixed"] * 1e9, label="mixed (Greenwood-Tripp)")
        axs[0].set_yscale("symlog", linthresh=1e-9)
        axs[0].set_ylabel("wear rate [mm^3/s]")
        axs[0].legend(fontsize=8)
        axs[1].semilogy(t["crank_deg"], np.maximum(t["hmin"], 1e-9) * 1e6)
        axs[1].axhline(1.0, color="k", ls="--", lw=0.8)
        axs[1].set_ylabel("h_min [um]")
        axs[1].set_xlabel("crank angle [deg]")
        axs[1].set_xlim(0, 720)
        for ax in axs:
            mark_dead_centres(ax)
            ax.grid(alpha=0.3)
        fig.suptitle(f"Fig 11 equivalent: 3000 rpm / 110 N m / 400 um ({preset})")
        fig.tight_layout()
        figs[f"fig11{tag}"] = _save(fig, out_dir, f"fig11_wear_crank{tag}.png")

    # Fig 12: all 27 wear rates, both presets and the paper
    fig, ax = plt.subplots(figsize=(11, 4.5))
    x = np.arange(1, 28)
    width = 0.8 / (1 + 2 * len(presets))
    k = 0
    ax.bar(
        x + (k - len(presets)) * width,
        np.maximum(PAPER_TABLE3, 1e-30),
        width,
        label="paper Table III",
        color="k",
    )
    for preset in presets:
        for key, lab in (
            ("wear_rate_paper_mm3_s", "eq 28 rule"),
            ("wear_rate_mixed_mm3_s", "mixed"),
        ):
            k += 1
            vals = [results[(preset, no)][0][key] for no in x]
            ax.bar(
                x + (k - len(presets)) * width,
                np.maximum(vals, 1e-30),
                width,
                label=f"{preset}: {lab}",
            )
    ax.set_yscale("log")
    ax.set_ylim(1e-14, 1e3)
    ax.set_xticks(x)
    ax.set_xlabel("condition (Table III numbering)")
    ax.set_ylabel("cycle-mean wear rate [mm^3/s] (0 not drawn)")
    ax.set_title("Fig 12 equivalent: wear rate for all 27 conditions")
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3, axis="y")
    figs["fig12"] = _save(fig, out_dir, "fig12_wear_all.png")

    # knock indicator for all 27
    fig, ax = plt.subplots(figsize=(11, 4))
    for i, preset in enumerate(presets):
        vals = [results[(preset, no)][0]["knock_indicator"] for no in x]
        vals = [float("nan") if v is None else v for v in vals]  # JSON null = not computed
        ax.bar(x + (i - 0.5 * (len(presets) - 1)) * 0.35, vals, 0.35, label=preset)
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xticks(x)
    ax.set_xlabel("condition (Table III numbering)")
    ax.set_ylabel("knock indicator (window SE peak ratio)")
    ax.set_yscale("log")
    ax.set_title("Knock indicator of the simulated vibration, all 27 conditions")
    ax.legend()
    ax.grid(alpha=0.3, axis="y")
    figs["knock"] = _save(fig, out_dir, "fig_knock_all.png")
    return figs


def _save(fig, out_dir, name):
    save_figure(fig, os.path.join(out_dir, name))
    return name
