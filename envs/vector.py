"""Numpy-batched surrogate of ``bigend/BearingWear-v1``.

``gym.make_vec("bigend/BearingWear-v1", num_envs=N, vectorization_mode="vector_entry_point")``
gives a :class:`BearingWearVectorEnv`: N units stepped together, one compiled call per
batch step (:func:`envs.batch.vector_step`). Each sub-environment keeps its own
generator, seeded like a single env (``seed + i``), and draws in the same order (the
compiled step draws through the generator's own ``next_double``, the call
``Generator.random`` makes: the same numbers), so sub-env i reproduces a single
``BearingWearEnv(fidelity="surrogate")`` reset with seed ``seed + i`` step for step.
Auto-reset follows Gymnasium's ``NEXT_STEP`` mode; ``max_episode_steps`` (from the
registration, 1000) truncates each sub-env as ``TimeLimit`` does for the single env.
Actions are checked as the single env checks them (:func:`envs.backend.check_actions`):
a continuous action outside ``[-1, 1]`` or not finite, or a discrete one that is not an
integer in 0-8, raises :class:`~simulator._validation.ValidationError` naming the first
offending sub-env (nothing is clipped).
"""

from __future__ import annotations

import ctypes
import math
import os
from collections.abc import Mapping

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numba import get_num_threads

from simulator._validation import ValidationError, check_choice, check_int
from simulator.vibration.features import FEATURE_NAMES

from ._nodes import LOG_FEATURES
from .backend import EnvPhysics, check_actions, reset_hours_stochastic, sample_unit
from .batch import (
    F_TERM,
    F_TRUNC,
    FAILURE_NAMES,
    K_FAIL,
    K_LAYER,
    K_NEXT,
    N_ROWS,
    N_UNIFORMS,
    R_CLEAR,
    R_DEPTH,
    R_DT,
    R_ENERGY,
    R_ES,
    R_FACTOR,
    R_HMIN,
    R_HOURS,
    R_LOAD,
    R_OIL,
    R_PEN,
    R_RATE,
    R_REWARD,
    R_RUL,
    R_SCAR,
    R_SPEED,
    R_VOL,
    R_X,
    UnitBatch,
    actions_in_box,
    rng_addresses,
    shared_hmin,
    vector_step,
    vector_step_parallel,
)
from .degradation import (
    O_C,
    O_DT,
    O_ES,
    O_FACTOR,
    O_HOURS,
    O_LAYER,
    O_NEXT,
    O_RATE,
    O_RATE_MIX,
    O_RUL,
    O_SCAR,
    O_X,
    S_C,
    S_FAIL,
    U_C0,
    U_LOGSIG,
    U_MU,
    U_MULT,
    U_STOCH,
)
from .response import N_DRAWS, surrogate_response
from .surrogate import structure_index

__all__ = [
    "BearingWearVectorEnv",
    "surrogate_response",
    "start_threads",
    "PARALLEL_MIN_ENVS",
]

#: ``parallel="auto"`` uses numba's threads from this many sub-envs on. Measured on the
#: 2-core host with two other jobs holding both cores (load 4, one process, serial and
#: parallel envs interleaved, best of 6): 8 sub-envs 105,600 steps/s serial against
#: 112,600 parallel, 16: 126,000 / 146,400, 32: 144,800 / 186,600, 64: 149,200 /
#: 202,200; at 8 the gain is within the noise, so two threads are not worth their CPU.
PARALLEL_MIN_ENVS = 16


def _usable_cpus() -> int:
    """CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _gomp_loaded() -> bool:
    """Whether a GNU OpenMP runtime is loaded in this process already (torch brings its
    own ``libgomp.so.1``; it reads ``OMP_WAIT_POLICY`` once, when loaded)."""
    try:
        ctypes.CDLL("libgomp.so.1", mode=os.RTLD_NOLOAD | os.RTLD_LAZY)
    except OSError:
        return False
    return True


def start_threads() -> bool:
    """Start numba's threading layer with passively waiting threads if nothing chose
    otherwise; returns whether its threads wait passively.

    With numba's ``omp`` layer (GNU OpenMP, the one this project's environment has), an
    idle thread spins by default: on a 2-core host shared with other jobs the spinning
    worker competes with the thread it waits for, and a 64-env step took milliseconds.
    So where the layer has not started yet, no OpenMP runtime is loaded and
    ``OMP_WAIT_POLICY`` is not set, it is set to ``passive`` while the layer starts
    (GNU OpenMP reads it when loaded) and removed again, so that child processes and
    anything reading the environment later see it as it was; ``GOMP_SPINCOUNT`` likewise
    (unless set) to :data:`SPIN_COUNT`, a short spin before an idle thread sleeps.
    Threads wait passively if that happened, if ``OMP_WAIT_POLICY`` is ``passive``
    anyway, or if the layer is not ``omp`` (``workqueue`` and ``tbb`` block when idle).
    A runtime loaded before (torch imported first) keeps the policy it was loaded with:
    then threads are passive only if ``OMP_WAIT_POLICY=passive`` was set by the user."""
    global _SET_PASSIVE
    import numba
    from numba.np.ufunc import parallel as npar

    policy = os.environ.get("OMP_WAIT_POLICY")
    if not getattr(npar, "_is_initialized", False) and policy is None and not _gomp_loaded():
        spin = "GOMP_SPINCOUNT" not in os.environ
        os.environ["OMP_WAIT_POLICY"] = "passive"
        if spin:
            os.environ["GOMP_SPINCOUNT"] = str(SPIN_COUNT)
        try:
            numba.get_num_threads()  # launches the threading layer
            _SET_PASSIVE = True
        finally:
            os.environ.pop("OMP_WAIT_POLICY", None)
            if spin:
                os.environ.pop("GOMP_SPINCOUNT", None)
    else:
        numba.get_num_threads()
    layer = numba.threading_layer()
    return layer != "omp" or _SET_PASSIVE or (policy or "").lower() == "passive"


#: Spins of an idle GNU OpenMP thread before it sleeps, set by :func:`start_threads`
#: (libgomp's ``GOMP_SPINCOUNT``; it estimates 100,000 spins per ms, so about 50 us;
#: its own defaults: 0 when passive, 300,000 when not set, about 3 ms). Purely passive
#: threads sleep after each parallel region and are woken through the kernel at the next
#: one, which on the 2-core VM cost about 80 us of a 64-env step's 230 us; a 50 us spin
#: outlasts the Python between two steps (about 30 us), so a stepping loop keeps its
#: threads awake, while a thread whose process does something else spins at most 50 us
#: per step (see :class:`BearingWearVectorEnv` for the measurements).
SPIN_COUNT = 5000

#: Whether :func:`start_threads` started numba's threading layer with passive waiting.
_SET_PASSIVE = False


_I_SPEED = FEATURE_NAMES.index("speed_rpm")
_I_LOAD = FEATURE_NAMES.index("load_nm")
_FLOATS = (np.dtype(np.float32), np.dtype(np.float64))


class BearingWearVectorEnv(VectorEnv):
    """N surrogate bearing-wear environments in one batch (see the module docstring).

    The keyword arguments are the single env's (:class:`envs.bearing_wear.BearingWearEnv`),
    plus ``max_episode_steps`` and ``parallel``.

    Each :meth:`step` is one compiled call over the sub-envs
    (:func:`envs.batch.vector_step`: set-points, each sub-env's uniforms from its own
    generator, degradation, h_min, features, rewards, flags and ``info``): no Python per
    sub-env but for the auto-resets (a new unit drawn). ``parallel`` spreads the
    sub-envs over numba's threads (:func:`envs.batch.vector_step_parallel`; bit-identical
    results whatever the number of threads): True, False, or ``"auto"`` (the default):
    threads when ``num_envs >= PARALLEL_MIN_ENVS`` (16), the process may run on two or
    more CPUs, numba has two or more threads and they wait passively
    (:func:`start_threads`); otherwise serial. The attribute :attr:`parallel` says which
    was chosen (on the first step).

    Measured on the 2-core host while two other jobs held both cores (load 3.4-4.6; 64
    units, held mid set-point, ``experiments/bench_env_interleaved.py``, each run against
    main of the same round): serial 155,000-232,000 steps/s (main 101,000-119,000);
    threads with passive waiting 232,000-312,000 (main's ``parallel=True``, whose OpenMP
    threads spin when idle: 16,000-31,000). Earlier, at load 3, the same threads with
    OpenMP's default (spinning) wait reached 530,000-550,000, and 50,000-140,000 minutes
    later: spinning is a gamble on a shared host, passive waiting is not. Since then the
    threads spin for :data:`SPIN_COUNT` (about 50 us) before they sleep: quiet host, best
    of three interleaved runs, 580,000 steps/s against 338,000 for passive waiting alone
    (serial 238,000 both); with two ``yes`` jobs holding both cores, 185,000-239,000
    against 135,000-318,000 (serial 148,000-183,000 and 151,000-228,000): no collapse.
    A process that
    already runs one busy thread per core (Dask workers, one env each) should pass
    ``parallel=False``; so should one that forks after the first parallel step (GNU
    OpenMP is not fork-safe).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        *,
        obs_mode: str = "features",
        action_type="continuous",
        physics: EnvPhysics | Mapping | None = None,
        surrogate_grid: str = "default",
        surrogate_workers: int | None = None,
        fidelity: str = "surrogate",
        render_mode=None,
        max_episode_steps: int | None = None,
        structure: str = "sampled",
        parallel: bool | str = "auto",
        ae_sensor=None,
    ):
        from simulator._validation import check_bool

        from .bearing_wear import BearingWearEnv

        if isinstance(parallel, str):
            check_choice("parallel", parallel, ("auto",))
            self._parallel_opt = "auto"
        else:
            self._parallel_opt = check_bool("parallel", parallel)
        self._parallel = self._parallel_opt is True

        num_envs = check_int("num_envs", num_envs, 1, 1_000_000)
        if max_episode_steps is not None:
            max_episode_steps = check_int("max_episode_steps", max_episode_steps, 1, 10**9)
        if render_mode is not None:
            raise ValidationError(f"render_mode={render_mode!r}: the vector env does not render")
        # the vector env is the batched surrogate: fidelity 'surrogate' only
        check_choice("fidelity", fidelity, ("surrogate",))
        if obs_mode == "signal":
            raise ValidationError(
                "obs_mode='signal' is not supported by the vector env: a raw window is one "
                "vibration synthesis per sub-env and step (about 12 ms, the full pipeline), "
                "which batching cannot share; use gymnasium.vector.SyncVectorEnv or "
                "AsyncVectorEnv over BearingWearEnv(obs_mode='signal')"
            )
        check_choice("obs_mode", obs_mode, ("features", "features+ae", "state"))
        self._template = BearingWearEnv(
            ae_sensor=ae_sensor,
            obs_mode=obs_mode,
            fidelity="surrogate",
            action_type=action_type,
            physics=physics,
            surrogate_grid=surrogate_grid,
            surrogate_workers=surrogate_workers,
            structure=structure,
        )
        self.num_envs = int(num_envs)
        self.physics = self._template.physics
        self.obs_mode = obs_mode
        self.action_type = action_type
        self.single_action_space = self._template.action_space
        self.single_observation_space = self._template.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.render_mode = None
        R, L = self._template._geometry()
        self._area = 2 * math.pi * R * L
        self._rngs = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        if max_episode_steps is not None and int(max_episode_steps) < 1:
            raise ValueError(f"max_episode_steps={max_episode_steps} must be >= 1")
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._sidx = np.zeros(self.num_envs, dtype=np.int64)
        self._batch = None
        self._closed_vec = False
        self._idx = np.arange(self.num_envs)
        self._q = np.empty((self.num_envs, 5))
        self._names = np.array(FAILURE_NAMES, dtype=object)
        self._layers = None
        # the fused step's constants (:meth:`_fused`, on the first step) and each
        # sub-env's generator addresses (:meth:`reset`)
        self._k_fn = None
        self._rng_fn = self._rng_st = None
        self._reset_defaults = None

    def __getstate__(self):
        # the generators' addresses are this process's: a copy (pickle, deepcopy) takes
        # its own generators' on its first step
        state = self.__dict__.copy()
        state["_rng_fn"] = state["_rng_st"] = None
        return state

    @property
    def parallel(self) -> bool:
        """Whether the sub-envs step on numba's threads (``"auto"`` is resolved on the
        first step: False until then)."""
        return bool(self._parallel)

    @property
    def table(self):
        return self._template.table

    def _setpoints(self, actions):
        from .bearing_wear import DISCRETE_ACTIONS

        # the single env's checker, per batch: (num_envs, 2) finite reals or (num_envs,)
        # integers in [0, 8]; a NaN, -1, 2.7 or a string is refused by name
        a = check_actions(actions, self.action_type, (self.num_envs,), len(DISCRETE_ACTIONS))
        if self.action_type == "discrete":
            a = DISCRETE_ACTIONS[a].astype(np.float64)
        # EnvPhysics.action_to_setpoint without its clip (check_actions refused anything
        # outside [-1, 1], so the clip is the identity)
        s0, s1 = self.physics.speed_range_rpm
        l0, l1 = self.physics.load_range_nm
        return s0 + 0.5 * (a[:, 0] + 1.0) * (s1 - s0), l0 + 0.5 * (a[:, 1] + 1.0) * (l1 - l0)

    def _batch_state(self):
        if self._batch is None:
            from simulator.params import default_preset

            sf = default_preset().surface
            R, L = self._template._geometry()
            # serial kernels for reset's evaluation: numba's threads are started by the
            # first step (start_threads), so that they wait passively
            self._batch = UnitBatch(
                self.num_envs, self.physics, self.table, R, L, sf.wear_coefficient,
                sf.hardness_hv,
            )  # fmt: skip
        return self._batch

    def _reset_units(self, idx, options):
        b = self._batch_state()
        opts = dict(options) if options else {}
        if opts:
            hours, stochastic = reset_hours_stochastic(opts)
        else:  # an auto-reset: the defaults, checked once
            if self._reset_defaults is None:
                self._reset_defaults = reset_hours_stochastic({})
            hours, stochastic = self._reset_defaults
        nominal = self._template.structure_mode == "nominal"
        n_structures = None if nominal else self.table.n_structures
        for i in idx:
            u = sample_unit(self._rngs[i], opts or None)
            b.set_unit(i, u, hours, stochastic)
            self._elapsed[i] = 0
            self._sidx[i] = 0 if nominal else structure_index(u.structure_seed, n_structures)

    def _respond(self, idx, speed, load, uniforms=None):
        b = self._batch
        q = self._q if idx.size == self.num_envs else np.empty((idx.size, 5))
        q[:, 0] = speed
        q[:, 1] = load
        q[:, 2] = np.log(b.S[idx, S_C])
        q[:, 3] = b.U[idx, U_MU]
        q[:, 4] = b.U[idx, U_LOGSIG]
        table = self.table
        if not hasattr(table, "_packed"):
            table._pack()
        rngs = self._rngs if idx is self._idx else [self._rngs[i] for i in idx]
        return surrogate_response(table, q, b.U[idx, U_MULT], rngs, self._sidx[idx], uniforms)

    def _obs(self, idx, q, speed, load, out, rate_now):
        if self.obs_mode == "features":
            lo, hi = self.single_observation_space.low, self.single_observation_space.high
            return np.clip(q["features"], lo, hi).astype(np.float32)
        if self.obs_mode == "features+ae":
            nf = len(FEATURE_NAMES)
            lo, hi = self.single_observation_space.low, self.single_observation_space.high
            feats = np.clip(q["features"], lo[:nf], hi[:nf]).astype(np.float32)
            return self._with_ae(feats, idx, out[:, O_RATE_MIX], out[:, O_LAYER])
        b = self._batch
        c0 = b.U[idx, U_C0]
        v = np.stack(
            [
                out[:, O_C] * 1e6,
                (out[:, O_C] - c0) * self._area * 1e9,
                q["hmin"] * 1e6,
                rate_now * 1e9,
                b.U[idx, U_MU] * 1e3,
                np.exp(b.U[idx, U_LOGSIG]) * 1e6,
                b.U[idx, U_MULT],
                c0 * 1e6,
                speed,
                load,
            ],
            axis=1,
        )
        return np.clip(v, 0.0, 1e7).astype(np.float32)

    def _with_ae(self, feats, idx, rate, layer):
        """The ``features+ae`` observation of the sub-envs ``idx``: the clipped float32
        ``feats``, then each one's AE reading (:mod:`envs.sensors`) with one normal from
        its own generator, after the step's other draws (as the single env: the same
        bits)."""
        b = self._batch
        sensor = self._template.ae_sensor
        lv = [
            b.ae_reading(sensor, i, rate[k], layer[k], self._rngs[i]) for k, i in enumerate(idx)
        ]
        return np.column_stack([feats, np.asarray(lv, dtype=np.float32)])

    def reset(self, *, seed=None, options=None):
        n = self.num_envs
        # VectorEnv.reset seeds self.np_random from an int only; a per-env list (the
        # Gymnasium API) seeds it from its first entry
        first = seed[0] if isinstance(seed, list | tuple) and len(seed) else seed
        if first is not None:
            first = check_int("seed" if first is seed else "seed[0]", first, 0)
        super().reset(seed=first)
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [check_int("seed", seed, 0) + i for i in range(n)]
        else:
            if isinstance(seed, (str, bytes, bool)) or not hasattr(seed, "__len__"):
                raise ValidationError(
                    f"seed={seed!r} must be None, an integer or a list of {n} integers"
                )
            seeds = list(seed)
            if len(seeds) != n:
                raise ValidationError(
                    f"seed={seed!r} has {len(seeds)} entries; allowed: None, an integer >= 0 "
                    f"or a list of exactly {n} integers >= 0 (one per sub-env)"
                )
            seeds = [
                None if s is None else check_int(f"seed[{i}]", s, 0) for i, s in enumerate(seeds)
            ]
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._rng_fn, self._rng_st = rng_addresses(self._rngs)
        idx = np.arange(n)
        self._reset_units(idx, options)
        mid = np.full(n, 4) if self.action_type == "discrete" else np.zeros((n, 2))
        speed, load = self._setpoints(mid)
        q = self._respond(idx, speed, load)
        out = self._batch.advance(None, speed, load, dt=0.0, commit=False).copy()
        self._autoreset[:] = False
        z = np.zeros(n)
        info = self._info(idx, q, speed, load, z, z, out)
        return self._obs(idx, q, speed, load, out, info["wear_rate_mm3_h"] / 1e9), info

    def _info(self, idx, q, speed, load, energy, penalty, out):
        ph = self.physics
        b = self._batch
        rate_now = out[:, O_RATE] * out[:, O_FACTOR]
        c = out[:, O_C]
        c0 = b.U[idx, U_C0]
        names = self._names
        if self._layers is None:
            self._layers = np.array(b.layer_names, dtype=object)
        layers = self._layers
        return {
            "operating_hours": out[:, O_HOURS].copy(),
            "step_hours": out[:, O_DT].copy(),
            "speed_rpm": speed,
            "load_nm": load,
            "clearance_um": c * 1e6,
            "wear_volume_mm3": (c - c0) * self._area * 1e9,
            "wear_depth_um": (c - c0) * 1e6,
            "scar_depth_um": out[:, O_SCAR] * 1e6,
            "layer": layers[out[:, O_LAYER].astype(np.int64)],
            "hmin_um": q["hmin"] * 1e6,
            "wear_rate_mm3_h": rate_now * 1e9,
            "wear_factor": out[:, O_FACTOR].copy(),
            "contamination": out[:, O_X].copy(),
            "oil_age_h": np.mod(out[:, O_HOURS], ph.oil_drain_h),
            "event_state": out[:, O_ES].copy(),
            "rul_h": out[:, O_RUL].copy(),
            "failure_mode_next": names[out[:, O_NEXT].astype(np.int64)],
            "failure": names[b.S[idx, S_FAIL].astype(np.int64)],
            "energy_kwh": energy,
            "reward_energy": energy,
            "reward_failure": -penalty,
            "wear_acceleration": np.full(idx.size, ph.wear_acceleration),
            "stochastic": b.U[idx, U_STOCH] > 0.5,
        }

    def _fused(self):
        """The constants of :func:`envs.batch.vector_step`, gathered once."""
        b = self._batch_state()
        table = self.table
        if not hasattr(table, "_packed"):
            table._pack()
        lo, hi = self.single_observation_space.low, self.single_observation_space.high
        feat = self.obs_mode != "state"
        nf = len(FEATURE_NAMES)
        lo, hi = lo[:nf], hi[:nf]
        n = self.num_envs
        ph = self.physics
        s0, s1 = ph.speed_range_rpm
        l0, l1 = ph.load_range_nm
        fa = table._ax
        self._k_sr = np.array([s0, s1, l0, l1], dtype=np.float64)
        self._k_args = (
            b._lt, *b._ax, b._rax, shared_hmin((b._lt, b._ax, b._rax), table), table._la0,
            *fa, table.feat_mu, table.feat_res, LOG_FEATURES, _I_SPEED, _I_LOAD,
        )  # fmt: skip
        self._k_tail = (
            b.cfg, b.terminal, self._elapsed,
            -1 if self.max_episode_steps is None else self.max_episode_steps,
            float(ph.failure_penalty_kwh), float(self._area), b._ones,
            np.ascontiguousarray(lo, dtype=np.float64),
            np.ascontiguousarray(hi, dtype=np.float64), feat,
        )  # fmt: skip
        self._k_obs_shape = (n, table.feat_mu.shape[5])
        self._k_ur = np.empty((n, N_DRAWS))
        self._k_us = np.zeros((n, N_UNIFORMS))
        if self._parallel_opt == "auto":
            self._parallel = (
                n >= PARALLEL_MIN_ENVS
                and _usable_cpus() >= 2
                and start_threads()
                and get_num_threads() >= 2
            )
        elif self._parallel:
            start_threads()
        self._k_fn = vector_step_parallel if self._parallel and n > 1 else vector_step
        if self._layers is None:
            self._layers = np.array(b.layer_names, dtype=object)

    def step(self, actions):
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        if self._closed_vec:
            raise RuntimeError("the environment is closed")
        n = self.num_envs
        # the usual case first: a float (num_envs, 2) C array inside the box goes to the
        # kernel as it is; everything else through the single env's checker (which names
        # what is wrong) and the discrete map
        a = actions
        if not (
            type(a) is np.ndarray
            and a.shape == (n, 2)
            and a.dtype in _FLOATS
            and a.flags.c_contiguous
            and self.action_type == "continuous"
            and actions_in_box(a)
        ):
            from .bearing_wear import DISCRETE_ACTIONS

            a = check_actions(actions, self.action_type, (n,), len(DISCRETE_ACTIONS))
            if self.action_type == "discrete":
                a = DISCRETE_ACTIONS[a].astype(np.float64)
        if self._k_fn is None:
            self._fused()
        if self._rng_fn is None:  # a copy's first step
            self._rng_fn, self._rng_st = rng_addresses(self._rngs)
        dead = self._autoreset
        if dead.any():
            # NEXT_STEP auto-reset: these sub-envs draw a new unit now and ignore their
            # action (the kernel evaluates them at the mid set-point without stepping)
            self._reset_units(np.flatnonzero(dead), None)
        b = self._batch
        info_a = np.empty((N_ROWS, n))
        codes = np.empty((3, n), dtype=np.int64)
        flags = np.empty((2, n), dtype=bool)
        obs = np.empty(self._k_obs_shape, dtype=np.float32)
        # (numba's threads only where parallel: get_num_threads starts its threading layer)
        nb = get_num_threads() if self._k_fn is vector_step_parallel else 1
        lc = np.log(b.S[self._idx, S_C])  # numpy's log, as the response's query takes it
        self._k_fn(
            a, self._k_sr, dead, *self._k_args, b.U, b.S, b._cache, self._sidx, lc,
            self._rng_fn, self._rng_st, self._k_ur, self._k_us, *self._k_tail, obs, info_a,
            codes, flags, b._out, self._idx, nb,
        )  # fmt: skip
        energy = info_a[R_ENERGY]
        info = {
            "operating_hours": info_a[R_HOURS],
            "step_hours": info_a[R_DT],
            "speed_rpm": info_a[R_SPEED],
            "load_nm": info_a[R_LOAD],
            "clearance_um": info_a[R_CLEAR],
            "wear_volume_mm3": info_a[R_VOL],
            "wear_depth_um": info_a[R_DEPTH],
            "scar_depth_um": info_a[R_SCAR],
            "layer": self._layers[codes[K_LAYER]],
            "hmin_um": info_a[R_HMIN],
            "wear_rate_mm3_h": info_a[R_RATE],
            "wear_factor": info_a[R_FACTOR],
            "contamination": info_a[R_X],
            "oil_age_h": info_a[R_OIL],
            "event_state": info_a[R_ES],
            "rul_h": info_a[R_RUL],
            "failure_mode_next": self._names[codes[K_NEXT]],
            "failure": self._names[codes[K_FAIL]],
            "energy_kwh": energy,
            "reward_energy": energy,
            "reward_failure": info_a[R_PEN],
            "wear_acceleration": np.full(n, self.physics.wear_acceleration),
            "stochastic": b.U[:, U_STOCH] > 0.5,
        }
        if self.obs_mode == "features+ae":
            obs = self._with_ae(obs, self._idx, b._out[:, O_RATE_MIX], codes[K_LAYER])
        elif self.obs_mode == "state":
            obs = self._state_obs(info_a)
        return obs, info_a[R_REWARD], flags[F_TERM], flags[F_TRUNC], info

    def _state_obs(self, info_a):
        """The ``state`` observation from a step's ``info`` rows (as :meth:`_obs`)."""
        b = self._batch
        c0 = b.U[:, U_C0]
        v = np.stack(
            [
                info_a[R_CLEAR],
                info_a[R_VOL],
                info_a[R_HMIN],
                info_a[R_RATE] / 1e9 * 1e9,
                b.U[:, U_MU] * 1e3,
                np.exp(b.U[self._idx, U_LOGSIG]) * 1e6,
                b.U[:, U_MULT],
                c0 * 1e6,
                info_a[R_SPEED],
                info_a[R_LOAD],
            ],
            axis=1,
        )
        return np.clip(v, 0.0, 1e7).astype(np.float32)

    def close_extras(self, **kwargs):
        self._closed_vec = True
        self._template.close()
