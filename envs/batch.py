"""The state of N units and their v1 step, shared by the single and the vector env.

One :class:`UnitBatch` holds, per unit, the constants of the degradation law (viscosity,
roughness, event thresholds, layer scales: ``U``) and the state (clearance, service
hours, contamination level, health index, failure: ``S``); :meth:`UnitBatch.advance`
runs the compiled :func:`envs.degradation.degradation_step` over any subset of units.
The single env is a batch of one, so that it and the vector env give bit-identical
trajectories. The vector env steps through :func:`vector_step` (or
:func:`vector_step_parallel`): the same degradation step fused with the rest of a batch
step (set-points, uniforms, h_min, features, rewards, flags and ``info``) in one
compiled call, the same arithmetic in the same order per unit.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

from simulator._validation import ValidationError

from . import degradation as D
from ._interp import HMIN_COLUMNS, _locate, _log_hmin_into, draw_feature_row
from .backend import EnvPhysics, UnitParams

__all__ = [
    "UnitBatch",
    "N_UNIFORMS",
    "FAILURE_NAMES",
    "vector_step",
    "vector_step_parallel",
    "rng_addresses",
    "shared_hmin",
    "actions_in_box",
]

#: Uniform draws per unit and step for the contamination process.
N_UNIFORMS = 7

#: Failure code -> name (0: none).
FAILURE_NAMES = (None,) + D.EVENTS


def unit_constants(physics, layers, radius, length, k_table, h_table_hv, c0, viscosity,
                   roughness, wear_multiplier, stochastic):  # fmt: skip
    """Rows of the per-unit constants ``U`` of :func:`envs.degradation.degradation_step`
    (columns ``envs.degradation.U_*``) for units of initial clearances ``c0`` [m] and wear
    multipliers ``wear_multiplier`` (arrays of one length; the rest shared): the layers'
    rate scales, the clearances of the four events (the conformal scar's wear-through
    depths and the service limit), the film-collapse h_min and the health index's span.
    Shared by :class:`UnitBatch` and :class:`agents.prognostics.progpy_model.BearingWearModel`."""
    c0 = np.atleast_1d(np.asarray(c0, dtype=np.float64))
    mult = np.broadcast_to(np.asarray(wear_multiplier, dtype=np.float64), c0.shape)
    n = c0.shape[0]
    ph = physics
    area = 2.0 * math.pi * radius * length
    terminal = [e in ph.terminal_events for e in D.EVENTS]
    nb = len(layers) - 1
    U = np.zeros((n, D.U_WIDTH))
    U[:, D.U_MU] = viscosity
    U[:, D.U_LOGSIG] = math.log(roughness)
    U[:, D.U_C0] = c0
    U[:, D.U_HCRIT] = ph.film_collapse_ratio * roughness
    U[:, D.U_STOCH] = 1.0 if stochastic else 0.0
    U[:, D.U_MULT] = mult
    U[:, D.U_NB] = nb
    base = ph.wear_coefficient / k_table * mult * ph.wear_acceleration
    depth = 0.0
    ce = np.zeros((n, 4))
    for k, layer in enumerate(layers):
        U[:, D.U_SCALE + k] = base * h_table_hv / layer.hardness_hv
        depth += layer.thickness
        cl = c0 + np.array([D.scar_volume(depth, c, radius, length) for c in c0]) / area
        if k < nb:
            U[:, D.U_BREAK + k] = np.log(cl)
        ce[:, D.EVENTS.index(f"{layer.name}_wear_through")] = cl
    ce[:, D.EVENTS.index("clearance_limit")] = ph.clearance_limit_ratio * c0
    U[:, D.U_CEV : D.U_CEV + 4] = ce
    first = np.full(n, math.inf)
    for e in range(4):
        if terminal[e] and e != 2:
            first = np.where(ce[:, e] > 0, np.minimum(first, ce[:, e]), first)
    U[:, D.U_CFIRST] = first - c0
    return U


def unit_row(physics, layers, radius, length, k_table, h_table_hv, c0, viscosity, roughness,
             wear_multiplier, stochastic):  # fmt: skip
    """:func:`unit_constants` of one unit (``c0``, ``wear_multiplier`` floats), as one row,
    without the array overhead (a unit's auto-reset in the vector env): the same IEEE
    operations on the same numbers (a scalar +, -, *, / rounds as numpy's elementwise one),
    with numpy's own calls where it takes a logarithm or a scar volume, so the row is
    bit-identical to ``unit_constants(...)[0]``."""
    ph = physics
    c0a = np.atleast_1d(np.asarray(c0, dtype=np.float64))
    c = c0a[0]  # numpy's float64, as unit_constants iterates its array
    c0f = float(c)
    mult = float(np.asarray(wear_multiplier, dtype=np.float64))
    area = 2.0 * math.pi * radius * length
    nb = len(layers) - 1
    U = np.zeros(D.U_WIDTH)
    U[D.U_MU] = viscosity
    U[D.U_LOGSIG] = math.log(roughness)
    U[D.U_C0] = c0f
    U[D.U_HCRIT] = ph.film_collapse_ratio * roughness
    U[D.U_STOCH] = 1.0 if stochastic else 0.0
    U[D.U_MULT] = mult
    U[D.U_NB] = nb
    base = ph.wear_coefficient / k_table * mult * ph.wear_acceleration
    depth = 0.0
    ce = [0.0, 0.0, 0.0, 0.0]
    for k, layer in enumerate(layers):
        U[D.U_SCALE + k] = base * h_table_hv / layer.hardness_hv
        depth += layer.thickness
        cl = c0f + D.scar_volume(depth, c, radius, length) / area
        if k < nb:
            U[D.U_BREAK + k] = np.log(np.array([cl]))[0]
        ce[D.EVENTS.index(f"{layer.name}_wear_through")] = cl
    ce[D.EVENTS.index("clearance_limit")] = ph.clearance_limit_ratio * c0f
    U[D.U_CEV : D.U_CEV + 4] = ce
    first = math.inf
    for e in range(4):
        if D.EVENTS[e] in ph.terminal_events and e != 2 and ce[e] > 0:
            first = min(first, ce[e])
    U[D.U_CFIRST] = first - c0f
    return U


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
    parallel : bool
        Step batches of two or more units with
        :func:`envs.degradation.degradation_step_parallel` (numba threads; bit-identical
        results). Default False: see :class:`envs.vector.BearingWearVectorEnv`.
    """

    def __init__(self, n, physics: EnvPhysics, table, radius, length, k_table, h_table_hv,
                 parallel: bool = False):  # fmt: skip
        self.n = int(n)
        self.parallel = bool(parallel)
        self.physics = physics
        self.table = table
        self.R, self.L = radius, length
        self.area = 2.0 * math.pi * radius * length
        self.k_table, self.h_table = k_table, h_table_hv
        #: (hardness [Pa], wear coefficient [-]) of the table's wear rates
        self.table_surface = (h_table_hv * 9.80665e6, k_table)
        self.layers = D.SHELLS[physics.shell]
        self.layer_names = tuple(layer.name for layer in self.layers) + ("steel",)
        self.U = np.zeros((n, D.U_WIDTH))
        self.S = np.zeros((n, 5))
        self.terminal = np.array([e in physics.terminal_events for e in D.EVENTS])
        lt, ax, rax = table.life_table()
        self._lt, self._ax, self._rax = lt, ax, rax
        self._cmax = math.exp(ax[2][-1])
        self.cfg = D.make_cfg(physics, radius, length, k_table, h_table_hv)
        self._all = np.arange(n)
        self._ones = np.ones((n, 2))
        self._zeros_u = np.zeros((n, N_UNIFORMS))
        self._out = np.empty((n, D.OUT_WIDTH))
        # each unit's life profile at its last set-point (D.degradation_step_cached)
        self._cache = D.new_cache(n, ax[2].shape[0])

    # ------------------------------------------------------------------ views
    @property
    def c0(self):
        """Initial clearances [m]."""
        return self.U[:, D.U_C0]

    @property
    def c(self):
        """Clearances now [m]."""
        return self.S[:, D.S_C]

    @property
    def hours(self):
        """Service hours now [h]."""
        return self.S[:, D.S_HOURS]

    @property
    def x(self):
        """Contamination levels now [-]."""
        return self.S[:, D.S_X]

    @property
    def mu(self):
        return self.U[:, D.U_MU]

    @property
    def logsig(self):
        return self.U[:, D.U_LOGSIG]

    @property
    def stochastic(self):
        return self.U[:, D.U_STOCH] > 0.5

    @property
    def c_events(self):
        """Clearances of the four events [m] (<= 0: not a layer of this shell)."""
        return self.U[:, D.U_CEV : D.U_CEV + 4]

    # ------------------------------------------------------------------ units
    def ae_reading(self, sensor, i, rate_m3_h, layer, rng) -> float:
        """Unit ``i``'s acoustic-emission reading [dB] (:class:`envs.sensors.AESensor`)
        for the kernel's mixed-lubrication wear rate ``rate_m3_h`` (``O_RATE_MIX``) in
        layer ``layer`` (``O_LAYER``), with one normal from ``rng``."""
        scale = float(self.U[i, D.U_SCALE + int(layer)])
        return sensor.read(float(rate_m3_h), scale, self.table_surface, rng)

    def set_unit(self, i, unit: UnitParams, hours: float, stochastic: bool):
        """Put a new unit into slot ``i`` (checks it lies inside the table's box)."""
        self.table.check_unit(unit)
        c0 = unit.clearance0
        row = unit_row(
            self.physics, self.layers, self.R, self.L, self.k_table, self.h_table, c0,
            unit.viscosity, unit.roughness, unit.wear_multiplier, stochastic,
        )  # fmt: skip
        for e, v in enumerate(row[D.U_CEV : D.U_CEV + 4]):
            if v > self._cmax * (1 + 1e-12) and self.terminal[e]:
                # the limit scales with c0 (exactly for the service limit): the largest
                # initial clearance whose limit the table still covers
                c0_max = c0 * self._cmax / v
                raise ValidationError(
                    f"clearance_um={c0 * 1e6:.6g}: this unit's {D.EVENTS[e]} limit, clearance "
                    f"{v * 1e6:.1f} um, lies beyond the surrogate table's clearance axis (up "
                    f"to {self._cmax * 1e6:.1f} um); allowed clearance_um up to about "
                    f"{c0_max * 1e6:.0f} um with these physics, or lower clearance_limit_ratio"
                )
        self.U[i] = row
        self.S[i] = (c0, hours, 0.0, 1.0, 0.0)
        self._cache[i, D.C_KEY, 4] = 0.0  # the slot's cached profile is the old unit's

    # ------------------------------------------------------------------ step
    def _kernel(self, m):
        if self.parallel and m > 1:
            return D.degradation_step_parallel
        return D.degradation_step_cached

    def advance(self, idx, speed, load, uniforms=None, anchors=None, dt=None, commit=True):
        """Advance the units ``idx`` by one step at (speed, load); returns ``out``
        (M, ``envs.degradation.OUT_WIDTH``; columns ``envs.degradation.O_*``).

        ``dt`` overrides the step length [h] (0: evaluate the RUL without stepping);
        ``commit=False`` leaves the state as it was; ``anchors`` (M, 2): full fidelity's
        rate and h_min over the table's (default 1)."""
        idx = self._all if idx is None else np.asarray(idx, dtype=np.int64)
        m = idx.shape[0]
        cfg = self.cfg
        if dt is not None:
            cfg = cfg.copy()
            cfg[D.CFG_DT] = dt
        out = self._out[:m] if m == self.n else np.empty((m, D.OUT_WIDTH))
        a0, a1, a2, a3 = self._ax
        kernel = self._kernel(m)
        kernel(
            self._lt, a0, a1, a2, a3, self._rax, idx,
            np.ascontiguousarray(speed, dtype=np.float64),
            np.ascontiguousarray(load, dtype=np.float64), self.U, self.S,
            self._ones[:m] if anchors is None else np.ascontiguousarray(anchors),
            self._zeros_u[:m] if uniforms is None else np.ascontiguousarray(uniforms),
            cfg, self.terminal, commit, out, self._cache,
        )  # fmt: skip
        return out

    def advance_all(self, speed, load, uniforms):
        """:meth:`advance` of every unit by one committed step of the surrogate (no
        anchors, the configured step), for callers that hold ``speed``, ``load`` (N,)
        float64 and ``uniforms`` (N, :data:`N_UNIFORMS`) as C-contiguous arrays already;
        returns ``out`` (N, ``OUT_WIDTH``), overwritten by the next call."""
        a0, a1, a2, a3 = self._ax
        kernel = self._kernel(self.n)
        kernel(
            self._lt, a0, a1, a2, a3, self._rax, self._all, speed, load, self.U, self.S,
            self._ones, uniforms, self.cfg, self.terminal, True, self._out, self._cache,
        )  # fmt: skip
        return self._out


# --------------------------------------------------------------------------- vector step
#: Rows of the vector env's per-step float64 output ``info`` (:func:`vector_step`).
(R_HOURS, R_DT, R_SPEED, R_LOAD, R_CLEAR, R_VOL, R_DEPTH, R_SCAR, R_HMIN, R_RATE, R_FACTOR,
 R_X, R_OIL, R_ES, R_RUL, R_ENERGY, R_PEN, R_REWARD) = range(18)  # fmt: skip
#: Number of rows of ``info``.
N_ROWS = 18
#: Rows of the int64 output ``codes``: layer index, next failure code, failure code.
K_LAYER, K_NEXT, K_FAIL = range(3)
#: Rows of the bool output ``flags``: terminated, truncated.
F_TERM, F_TRUNC = range(2)


@intrinsic
def _next_double(typingctx, fn, state):
    """``fn(state)``: a numpy BitGenerator's ``next_double`` through its ctypes interface
    (:attr:`numpy.random.BitGenerator.ctypes`: the function's and the state's addresses,
    as integers), the call that ``Generator.random`` makes for each double it fills in."""
    if not (isinstance(fn, types.Integer) and isinstance(state, types.Integer)):
        return None
    sig = types.float64(fn, state)

    def codegen(context, builder, signature, args):
        i8p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.DoubleType(), [i8p])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(f, [builder.inttoptr(args[1], i8p)])

    return sig, codegen


def rng_addresses(rngs):
    """(next_double function, state) addresses (two uint64 arrays) of each generator's
    bit generator (:func:`_next_double`); the generators must stay alive while used."""
    fn = np.empty(len(rngs), dtype=np.uint64)
    st = np.empty(len(rngs), dtype=np.uint64)
    for i, g in enumerate(rngs):
        c = g.bit_generator.ctypes
        fn[i] = ctypes.cast(c.next_double, ctypes.c_void_p).value
        st[i] = c.state_address
    return fn, st


@njit(cache=True)
def _numba_log(a):
    """``np.log`` of an array as the compiled kernels take it (:func:`shared_hmin`)."""
    return np.log(a)


def shared_hmin(life, table):
    """Whether the response's h_min (:func:`envs._interp.interp_hmin` on the table's
    packed axes) equals, bit for bit, the one read from the degradation kernel's cached
    profile: the same life table, the same axes, and ``numpy.log`` of the speed axis equal
    to the compiled ``np.log`` the kernel takes. :func:`vector_step` reads the cache where
    it does and interpolates afresh where not."""
    lt, ax, _ = life
    if not hasattr(table, "_packed"):
        table._pack()
    if lt is not table.life_table()[0] or table._n_rough != lt.shape[4] - HMIN_COLUMNS:
        return False
    for a, b in zip(ax, table._ax, strict=True):
        if a.shape != b.shape or not np.array_equal(a.view(np.uint64), b.view(np.uint64)):
            return False
    la0 = _numba_log(ax[0])
    return bool(np.array_equal(la0.view(np.uint64), table._la0.view(np.uint64)))


@njit(cache=True)
def actions_in_box(acts):
    """True if every action lies in [-1, 1] (False for NaN)."""
    for m in range(acts.shape[0]):
        for j in range(acts.shape[1]):
            v = acts[m, j]
            if not (v >= -1.0 and v <= 1.0):
                return False
    return True


@njit(cache=True)
def _vector_block(lo, hi, acts, sr, dead, lt, a0, a1, a2, a3, rax, hshare, la0r, fa0, fa1, fa2,
                  fa3, fmu, fres, log_mask, i_speed, i_load, U, S, cache, sidx, lc, rng_fn,
                  rng_st, ur, us, cfg, terminal, elapsed, max_steps, penalty_kwh, area, ones,
                  olo, ohi, features, obs, info, codes, flags, out, idx):  # fmt: skip
    """The sub-envs ``lo <= m < hi`` of :func:`vector_step`, one after the other on one
    set of scratch arrays (a call per block, not per sub-env: a call's arguments cost)."""
    n2 = a2.shape[0]
    la0 = np.log(a0)
    lr_own = np.empty(n2)
    hm_own = np.empty(n2)
    gcum = np.empty(n2)
    w = np.empty(4)
    times = np.empty(3)
    jumps = np.empty(3)
    frow = np.empty(fmu.shape[5])
    prof = np.empty(n2)
    buf = np.zeros(156)
    for m in range(lo, hi):
        d = dead[m]
        n = idx[m]
        # the set-point: EnvPhysics.action_to_setpoint (the mid set-point for an auto-reset)
        a_s = 0.0 if d else acts[m, 0]
        a_l = 0.0 if d else acts[m, 1]
        sp = sr[0] + 0.5 * (a_s + 1.0) * (sr[1] - sr[0])
        ld = sr[2] + 0.5 * (a_l + 1.0) * (sr[3] - sr[2])
        info[R_SPEED, m] = sp
        info[R_LOAD, m] = ld
        # the sub-env's uniforms from its own generator, in Generator.random's order: the
        # response's two, then (unless it auto-resets) the degradation step's
        fn = rng_fn[m]
        st = rng_st[m]
        ur[m, 0] = _next_double(fn, st)
        ur[m, 1] = _next_double(fn, st)
        if not d:
            for k in range(us.shape[1]):
                us[m, k] = _next_double(fn, st)
        # the degradation step (an auto-reset: the state at the mid set-point, not stepped)
        D._step_one(m, lt, a0, a1, a2, a3, rax, idx, info[R_SPEED], info[R_LOAD], U, S, ones,
                    us, cfg, terminal, not d, out, cache, la0, lr_own, hm_own, gcum, w, times,
                    jumps, 0.0 if d else cfg[D.CFG_DT])  # fmt: skip
        # the response at the clearance before the step: h_min and the features
        mu = U[n, D.U_MU]
        i2, f2 = _locate(fa2, lc[m])
        if hshare:
            hm = cache[n, D.C_HM]
            hmin = math.exp(hm[i2] * (1.0 - f2) + hm[i2 + 1] * f2)
        else:
            _log_hmin_into(lt, lt.shape[4] - HMIN_COLUMNS, la0r, fa1, fa3, sp, ld, mu, i2,
                           i2 + 2, prof, buf)  # fmt: skip
            hmin = math.exp(prof[i2] * (1.0 - f2) + prof[i2 + 1] * f2)
        if features:
            draw_feature_row(fmu, fres, fa0, fa1, fa2, fa3, sp, ld, lc[m], mu, sidx[n],
                             ur[m, 0], ur[m, 1], log_mask, frow)  # fmt: skip
            frow[i_speed] = sp
            frow[i_load] = ld
            for k in range(frow.shape[0]):
                v = frow[k]
                if v < olo[k]:
                    v = olo[k]
                if v > ohi[k]:
                    v = ohi[k]
                obs[m, k] = v
        # rewards, flags and info (the vector env's formulas, element by element)
        fail = S[n, D.S_FAIL] > 0.0
        t_el = 0.0 if d else out[m, D.O_DT]
        term = (not d) and fail
        energy = ld * sp * math.pi / 30.0 * t_el / 1000.0
        pen = penalty_kwh if term else 0.0
        if not d:
            elapsed[n] += 1
        trunc = (not d) and (not term) and max_steps >= 0 and elapsed[n] >= max_steps
        flags[F_TERM, m] = term
        flags[F_TRUNC, m] = trunc
        dead[m] = term or trunc  # the next step's auto-reset
        c = out[m, D.O_C]
        c0 = U[n, D.U_C0]
        hours = out[m, D.O_HOURS]
        info[R_HOURS, m] = hours
        info[R_DT, m] = out[m, D.O_DT]
        info[R_CLEAR, m] = c * 1e6
        info[R_VOL, m] = (c - c0) * area * 1e9
        info[R_DEPTH, m] = (c - c0) * 1e6
        info[R_SCAR, m] = out[m, D.O_SCAR] * 1e6
        info[R_HMIN, m] = hmin * 1e6
        info[R_RATE, m] = out[m, D.O_RATE] * out[m, D.O_FACTOR] * 1e9
        info[R_FACTOR, m] = out[m, D.O_FACTOR]
        info[R_X, m] = out[m, D.O_X]
        info[R_OIL, m] = hours % cfg[D.CFG_DRAIN]  # np.mod's floor remainder
        info[R_ES, m] = out[m, D.O_ES]
        info[R_RUL, m] = out[m, D.O_RUL]
        info[R_ENERGY, m] = energy
        info[R_PEN, m] = -pen
        info[R_REWARD, m] = energy - pen
        codes[K_LAYER, m] = int(out[m, D.O_LAYER])
        codes[K_NEXT, m] = int(out[m, D.O_NEXT])
        codes[K_FAIL, m] = int(S[n, D.S_FAIL])


@njit(cache=True)
def vector_step(acts, sr, dead, lt, a0, a1, a2, a3, rax, hshare, la0r, fa0, fa1, fa2, fa3,
                fmu, fres, log_mask, i_speed, i_load, U, S, cache, sidx, lc, rng_fn, rng_st, ur,
                us, cfg, terminal, elapsed, max_steps, penalty_kwh, area, ones, olo, ohi,
                features, obs, info, codes, flags, out, idx, nblocks=1):  # fmt: skip
    """One step of every sub-env of :class:`envs.vector.BearingWearVectorEnv` in one
    compiled call: per sub-env the set-point of its action, its uniforms drawn from its
    own generator, the degradation step (:func:`envs.degradation.degradation_step_cached`;
    ``dead`` sub-envs auto-reset: evaluated at the mid set-point with ``dt = 0`` and not
    committed), the response at the clearance before the step (h_min from the step's
    cached life profile where :func:`shared_hmin` holds, else
    :func:`envs._interp.interp_hmin`'s arithmetic; the features of
    :func:`envs._interp.draw_features`, clipped into ``[olo, ohi]`` as float32), and the
    reward, flags and ``info`` rows (``R_*``, ``K_*``, ``F_*``). The same arithmetic as
    the separate calls, in the same order per sub-env: bit-identical to them.

    ``acts`` (N, 2) float32 or float64 lie in [-1, 1] (checked before); ``sr``: speed
    range [rpm], load range [N m]; ``dead`` (N,) bool: the sub-envs that auto-reset now,
    overwritten with those that will at the next step; ``lc`` (N,): ``numpy.log`` of the
    clearances [log m]; ``elapsed`` (N,) int64: steps of each episode, incremented;
    ``max_steps``: the time limit (-1: none); ``features``: fill ``obs``; ``nblocks``:
    unused (the signature of :func:`vector_step_parallel`).
    """
    _vector_block(0, idx.shape[0], acts, sr, dead, lt, a0, a1, a2, a3, rax, hshare, la0r, fa0,
                  fa1, fa2, fa3, fmu, fres, log_mask, i_speed, i_load, U, S, cache, sidx, lc,
                  rng_fn, rng_st, ur, us, cfg, terminal, elapsed, max_steps, penalty_kwh, area,
                  ones, olo, ohi, features, obs, info, codes, flags, out, idx)  # fmt: skip


@njit(cache=True, parallel=True)
def vector_step_parallel(acts, sr, dead, lt, a0, a1, a2, a3, rax, hshare, la0r, fa0, fa1, fa2,
                         fa3, fmu, fres, log_mask, i_speed, i_load, U, S, cache, sidx, lc,
                         rng_fn, rng_st, ur, us, cfg, terminal, elapsed, max_steps,
                         penalty_kwh, area, ones, olo, ohi, features, obs, info, codes, flags,
                         out, idx, nblocks):  # fmt: skip
    """:func:`vector_step` with the sub-envs in one contiguous block per numba thread
    (``prange`` over the blocks, :func:`_vector_block`: each with its own scratch arrays).
    Each sub-env is computed by the same code and writes only its own entries (its
    generator, its rows of ``S``, ``cache`` and the outputs), so the results are
    bit-identical to the serial step whatever the number of threads. ``nblocks``: the
    number of blocks, the number of numba's threads (:func:`numba.get_num_threads`;
    passed in, as calling it here would keep the function out of numba's cache)."""
    n = idx.shape[0]
    nb = max(min(n, nblocks), 1)
    for b in prange(nb):
        _vector_block((b * n) // nb, ((b + 1) * n) // nb, acts, sr, dead, lt, a0, a1, a2, a3,
                      rax, hshare, la0r, fa0, fa1, fa2, fa3, fmu, fres, log_mask, i_speed,
                      i_load, U, S, cache, sidx, lc, rng_fn, rng_st, ur, us, cfg, terminal,
                      elapsed, max_steps, penalty_kwh, area, ones, olo, ohi, features, obs,
                      info, codes, flags, out, idx)  # fmt: skip
