"""Figures of a dataset: degradation paths of a sample of units, lives and failure modes."""

from __future__ import annotations

import os

import numpy as np

from . import layout as L

__all__ = ["write_figures", "SAMPLE_UNITS"]

#: Units drawn in the path figure (the first of the training split, then the others).
SAMPLE_UNITS = 8


def _save(fig, path: str) -> None:
    import io

    buf = io.BytesIO()
    # no timestamp or software tag in the PNG: same bytes on every run
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    L.atomic_write_bytes(path, buf.getvalue())


def write_figures(root: str, sides: list[dict], splits: dict) -> list[str]:
    """Under matplotlib's default style (so that the bytes do not depend on what the calling
    process set in ``rcParams``, e.g. a test session's earlier plots), :func:`_write`."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    with plt.style.context("default"), matplotlib.rc_context({"svg.hashsalt": "bigend"}):
        return _write(root, sides, splits)


def _write(root: str, sides: list[dict], splits: dict) -> list[str]:
    """Write ``figures/paths.png`` (clearance [um] and knock indicator ``knock_ratio``
    [-] against operating hours [h] for up to :data:`SAMPLE_UNITS` units) and
    ``figures/lives.png`` (histogram of unit lives [h], failed and censored, and counts
    of failure modes). Returns the file names relative to ``root``."""
    import matplotlib.pyplot as plt
    import pyarrow.parquet as pq

    os.makedirs(os.path.join(root, L.FIGURES_DIR), exist_ok=True)
    order = list(splits["train"]) + list(splits["validation"]) + list(splits["test"])
    sample = sorted(order[:SAMPLE_UNITS])
    knock = L.feature_column_names()[L.FEATURE_NAMES.index("knock_ratio")]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for u in sample:
        t = pq.read_table(L.shard_path(root, u), columns=["operating_hours", "clearance_um", knock])
        h = t.column("operating_hours").to_numpy()
        a1.plot(h, t.column("clearance_um").to_numpy(), lw=1, label=f"unit {u}")
        a2.plot(h, t.column(knock).to_numpy(), lw=1)
    a1.set_ylabel("clearance [um]")
    a2.set_ylabel("knock_ratio [-]")
    a2.set_xlabel("operating hours [h]")
    a1.legend(fontsize=7, ncol=2)
    a1.set_title("degradation paths of a sample of units")
    fig.tight_layout()
    _save(fig, os.path.join(root, L.FIGURES_DIR, "paths.png"))
    plt.close(fig)

    lives_f = np.array([s["life_h"] for s in sides if not s["censored"]], dtype=float)
    lives_c = np.array([s["life_h"] for s in sides if s["censored"]], dtype=float)
    fig, (b1, b2) = plt.subplots(1, 2, figsize=(9, 3.5))
    allv = np.concatenate([lives_f, lives_c])
    bins = np.linspace(0.0, float(allv.max()) if allv.size and allv.max() > 0 else 1.0, 21)
    b1.hist([lives_f, lives_c], bins=bins, stacked=True, label=["failed", "censored"])
    b1.set_xlabel("life [h]")
    b1.set_ylabel("units")
    b1.legend()
    modes = sorted({s["failure"] for s in sides if not s["censored"]})
    counts = [sum(1 for s in sides if not s["censored"] and s["failure"] == m) for m in modes]
    if lives_c.size:
        modes, counts = [*modes, "censored"], [*counts, int(lives_c.size)]
    b2.bar(range(len(modes)), counts)
    b2.set_xticks(range(len(modes)), modes, rotation=20, fontsize=8)
    b2.set_ylabel("units")
    b2.set_title("failure modes")
    fig.tight_layout()
    _save(fig, os.path.join(root, L.FIGURES_DIR, "lives.png"))
    plt.close(fig)
    return [f"{L.FIGURES_DIR}/paths.png", f"{L.FIGURES_DIR}/lives.png"]
