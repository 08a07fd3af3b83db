"""The state of N units and their v1 step, shared by the single and the vector env.

One :class:`UnitBatch` holds, per unit, the hidden parameters, the degradation state
(clearance, service hours, contamination level, health index) and the event thresholds;
:meth:`UnitBatch.advance` runs the compiled :func:`envs.degradation.degradation_step`
over any subset of units. The single env is a batch of one, so that it and the vector env
give bit-identical trajectories.
"""

from __future__ import annotations

import math

import numpy as np

from .backend import EnvPhysics, UnitParams
from .degradation import EVENTS, SHELLS, degradation_step, scar_depth_kernel, scar_volume

__all__ = ["UnitBatch", "N_UNIFORMS", "FAILURE_NAMES"]

#: Uniform draws per unit and step for the contamination process.
N_UNIFORMS = 7

#: Failure code -> name (0: none).
FAILURE_NAMES = (None,) + EVENTS


class UnitBatch:
    """N units' degradation state (see the module docstring).

    Parameters
    ----------
    n : int
        Number of units.
    physics : EnvPhysics
    table : envs.surrogate.ResponseTable
        Supplies the life table (wear rate and h_min against clearance).
    radius, length : float
        Bearing radius and length [m].
    k_table, h_table_hv : float
        Wear coefficient [-] and hardness [HV] the table's wear rates were computed with.
    """

    def __init__(self, n, physics: EnvPhysics, table, radius, length, k_table, h_table_hv):
        self.n = int(n)
        self.physics = physics
        self.table = table
        self.R, self.L = radius, length
        self.area = 2.0 * math.pi * radius * length
        self.k_table, self.h_table = k_table, h_table_hv
        self.layers = SHELLS[physics.shell]
        nb = len(self.layers) - 1
        self.c0 = np.zeros(n)
        self.c = np.zeros(n)
        self.hours = np.zeros(n)
        self.x = np.zeros(n)
        self.es = np.ones(n)
        self.mu = np.zeros(n)
        self.logsig = np.zeros(n)
        self.mult = np.ones(n)
        self.c_events = np.zeros((n, 4))
        self.breaks = np.zeros((n, nb))
        self.scales = np.ones((n, nb + 1))
        self.hcrit = np.zeros(n)
        self.stochastic = np.ones(n, dtype=bool)
        self.failure = np.zeros(n, dtype=np.int64)
        self.terminal = np.array([e in physics.terminal_events for e in EVENTS])
        self._ones = np.ones(n)
        self._c_first = np.full(n, math.inf)
        lt, ax, rax = table.life_table()
        self._lt, self._ax, self._rax = lt, ax, rax
        self._clim = (math.exp(ax[2][0]), math.exp(ax[2][-1]))

    # ------------------------------------------------------------------ units
    def set_unit(self, i, unit: UnitParams, hours: float, stochastic: bool):
        """Put a new unit into slot ``i`` (checks it lies inside the table's box)."""
        ph = self.physics
        self.table.check_unit(unit)
        c0 = unit.clearance0
        self.c0[i] = c0
        self.c[i] = c0
        self.hours[i] = hours
        self.x[i] = 0.0
        self.es[i] = 1.0
        self.mu[i] = unit.viscosity
        self.logsig[i] = math.log(unit.roughness)
        self.mult[i] = unit.wear_multiplier
        self.stochastic[i] = stochastic
        self.failure[i] = 0
        base = ph.wear_coefficient / self.k_table * unit.wear_multiplier * ph.wear_acceleration
        depth = 0.0
        ce = np.zeros(4)
        for k, layer in enumerate(self.layers):
            self.scales[i, k] = base * self.h_table / layer.hardness_hv
            depth += layer.thickness
            cl = c0 + scar_volume(depth, c0, self.R, self.L) / self.area
            if k < len(self.layers) - 1:
                self.breaks[i, k] = math.log(cl)
            ce[EVENTS.index(f"{layer.name}_wear_through")] = cl
        ce[EVENTS.index("clearance_limit")] = ph.clearance_limit_ratio * c0
        for e, v in enumerate(ce):
            if v > self._clim[1] * (1 + 1e-12) and self.terminal[e]:
                raise ValueError(
                    f"the {EVENTS[e]} limit of this unit, clearance {v * 1e6:.1f} um, lies "
                    f"beyond the surrogate table's clearance axis (up to "
                    f"{self._clim[1] * 1e6:.1f} um): lower clearance_limit_ratio or the "
                    "unit's clearance_um"
                )
        self.c_events[i] = ce
        clim = [ce[e] for e in range(4) if self.terminal[e] and e != 2 and ce[e] > 0]
        self._c_first[i] = (min(clim) if clim else math.inf) - c0
        self.hcrit[i] = ph.film_collapse_ratio * unit.roughness

    # ------------------------------------------------------------------ step
    def advance(
        self, idx, speed, load, uniforms, anchor_r=None, anchor_h=None, dt=None, commit=True
    ):
        """Advance the units ``idx`` by one step at (speed, load); returns ``out[idx]``.

        ``dt`` overrides the step length [h] (0: evaluate the RUL without stepping);
        ``commit=False`` leaves the state as it was."""
        ph = self.physics
        dt = float(ph.hours_per_step) if dt is None else float(dt)
        idx = np.asarray(idx)
        m = idx.size
        a0, a1, a2, a3 = self._ax
        allu = m == self.n and (m == 1 or np.array_equal(idx, np.arange(self.n)))

        def take(arr):
            return arr if allu else arr[idx]

        if anchor_r is None:
            anchor_r = anchor_h = self._ones[:m]
        st = take(self.stochastic)
        out = np.empty((m, 8))
        flags = (bool(st[0]),) if (st.all() or not st.any()) else (True, False)
        for flag in flags:
            sel = slice(None) if len(flags) == 1 else np.flatnonzero(st == flag)
            o = out if len(flags) == 1 else np.empty((len(sel), 8))
            ii = idx if len(flags) == 1 else idx[sel]

            def pick(arr, ii=ii, sel=sel):
                if len(flags) == 1:
                    return take(arr)
                return arr[ii]

            degradation_step(
                self._lt, a0, a1, a2, a3, self._rax,
                np.ascontiguousarray(speed[sel], dtype=np.float64),
                np.ascontiguousarray(load[sel], dtype=np.float64),
                pick(self.mu), pick(self.logsig), pick(self.c), pick(self.c_events),
                pick(self.breaks), pick(self.scales), pick(self.hcrit), self.terminal,
                np.ascontiguousarray(anchor_r[sel]), np.ascontiguousarray(anchor_h[sel]),
                pick(self.hours), pick(self.x), dt, float(ph.oil_drain_h),
                float(ph.oil_ageing), ph.contamination_rate_per_kh / 1000.0,
                float(ph.contamination_jump_mean), float(ph.contamination_tau_h), flag,
                np.ascontiguousarray(uniforms[sel]), self.area, 1e9, o,
            )  # fmt: skip
            if len(flags) > 1:
                out[sel] = o
        if not commit:
            return out
        self.c[idx] = out[:, 0]
        self.hours[idx] = out[:, 1]
        self.x[idx] = out[:, 2]
        self.failure[idx] = out[:, 4].astype(np.int64)
        # health index: linear in clearance towards the nearest clearance-defined
        # terminal event, never rising, exactly 0 at any failure
        c0 = take(self.c0)
        frac = (out[:, 0] - c0) / (self._c_first if allu else self._c_first[idx])
        es = np.minimum(take(self.es), np.clip(1.0 - frac, 0.0, 1.0))
        es[out[:, 4] > 0] = 0.0
        self.es[idx] = es
        return out

    def multiplier(self, idx):
        """Wear-coefficient factor m = a (1 + X) now [-] (oil ageing, contamination)."""
        ph = self.physics
        age = np.mod(self.hours[idx], ph.oil_drain_h)
        return (1.0 + ph.oil_ageing * age / ph.oil_drain_h) * (1.0 + self.x[idx])

    def scar_depth(self, idx):
        """Maximum scar depth of the units [m] (conformal scar holding the wear volume)."""
        return np.array(
            [scar_depth_kernel((self.c[i] - self.c0[i]) * self.area, self.c0[i], self.R, self.L)
             for i in np.atleast_1d(idx)]
        )  # fmt: skip

    def layer_names(self, idx):
        """Name of the layer at the bottom of each unit's scar."""
        out = []
        for i in np.atleast_1d(idx):
            u = math.log(self.c[i])
            k = int(np.sum(self.breaks[i] <= u))
            lining_through = self.c[i] >= self.c_events[i, EVENTS.index("lining_wear_through")]
            out.append("steel" if lining_through else self.layers[k].name)
        return out
