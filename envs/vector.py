"""Numpy-batched surrogate of ``bigend/BearingWear-v1``.

``gym.make_vec("bigend/BearingWear-v1", num_envs=N, vectorization_mode="vector_entry_point")``
gives a :class:`BearingWearVectorEnv`: N units stepped together with one batched table
interpolation. Each sub-environment keeps its own generator, seeded like a single env
(``seed + i``), and draws in the same order, so sub-env i reproduces a single
``BearingWearEnv(fidelity="surrogate")`` reset with seed ``seed + i`` step for step.
Auto-reset follows Gymnasium's ``NEXT_STEP`` mode; ``max_episode_steps`` (from the
registration, 1000) truncates each sub-env as ``TimeLimit`` does for the single env.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .backend import EnvPhysics, reset_hours_stochastic, sample_unit
from .batch import FAILURE_NAMES, N_UNIFORMS, UnitBatch
from .response import surrogate_response
from .surrogate import structure_index

__all__ = ["BearingWearVectorEnv", "surrogate_response"]


class BearingWearVectorEnv(VectorEnv):
    """N surrogate bearing-wear environments in one batch (see the module docstring)."""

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
    ):
        from .bearing_wear import BearingWearEnv

        if int(num_envs) < 1:
            raise ValueError(f"num_envs={num_envs} must be >= 1")
        if fidelity != "surrogate":
            raise ValueError(
                "the vector env is the batched surrogate: fidelity must be 'surrogate'"
            )
        if obs_mode == "signal":
            raise ValueError(
                "obs_mode='signal' is not supported by the vector env: a raw window is one "
                "vibration synthesis per sub-env and step (about 12 ms, the full pipeline), "
                "which batching cannot share; use gymnasium.vector.SyncVectorEnv or "
                "AsyncVectorEnv over BearingWearEnv(obs_mode='signal')"
            )
        if obs_mode not in ("features", "state"):
            raise ValueError(
                f"obs_mode={obs_mode!r}: the vector env supports 'features' and 'state'"
            )
        self._template = BearingWearEnv(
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

    @property
    def table(self):
        return self._template.table

    def _setpoints(self, actions):
        a = np.asarray(actions)
        if self.action_type == "discrete":
            from .bearing_wear import DISCRETE_ACTIONS

            a = DISCRETE_ACTIONS[a.astype(np.int64)].astype(np.float64)
        a = np.asarray(a, dtype=np.float64).reshape(self.num_envs, 2)
        return self.physics.action_to_setpoint(a)

    def _batch_state(self):
        if self._batch is None:
            from simulator.params import default_preset

            sf = default_preset().surface
            R, L = self._template._geometry()
            self._batch = UnitBatch(
                self.num_envs, self.physics, self.table, R, L, sf.wear_coefficient,
                sf.hardness_hv,
            )  # fmt: skip
        return self._batch

    def _reset_units(self, idx, options):
        b = self._batch_state()
        opts = dict(options) if options else {}
        hours, stochastic = reset_hours_stochastic(opts)
        for i in idx:
            u = sample_unit(self._rngs[i], opts or None)
            b.set_unit(i, u, hours, stochastic)
            self._elapsed[i] = 0
            self._sidx[i] = (
                0
                if self._template.structure_mode == "nominal"
                else structure_index(u.structure_seed, self.table.n_structures)
            )

    def _respond(self, idx, speed, load):
        b = self._batch
        q = np.empty((idx.size, 5))
        q[:, 0] = speed
        q[:, 1] = load
        q[:, 2] = np.log(b.c[idx])
        q[:, 3] = b.mu[idx]
        q[:, 4] = b.logsig[idx]
        if not hasattr(self.table, "_packed"):
            self.table._pack()
        return surrogate_response(
            self.table, q, b.mult[idx], [self._rngs[i] for i in idx], self._sidx[idx]
        )

    def _obs(self, idx, q, speed, load, rate_now):
        if self.obs_mode == "features":
            lo, hi = self.single_observation_space.low, self.single_observation_space.high
            return np.clip(q["features"], lo, hi).astype(np.float32)
        b = self._batch
        v = np.stack(
            [
                b.c[idx] * 1e6,
                (b.c[idx] - b.c0[idx]) * self._area * 1e9,
                q["hmin"] * 1e6,
                rate_now * 1e9,
                b.mu[idx] * 1e3,
                np.exp(b.logsig[idx]) * 1e6,
                b.mult[idx],
                b.c0[idx] * 1e6,
                speed,
                load,
            ],
            axis=1,
        )
        return np.clip(v, 0.0, 1e7).astype(np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"got {len(seeds)} seeds for {n} environments")
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        idx = np.arange(n)
        self._reset_units(idx, options)
        mid = np.full(n, 4) if self.action_type == "discrete" else np.zeros((n, 2))
        speed, load = self._setpoints(mid)
        q = self._respond(idx, speed, load)
        out = self._batch.advance(idx, speed, load, np.zeros((n, N_UNIFORMS)), dt=0.0,
                                  commit=False)  # fmt: skip
        self._autoreset[:] = False
        z = np.zeros(n)
        info = self._info(idx, q, speed, load, z, z, out)
        return self._obs(idx, q, speed, load, info["wear_rate_mm3_h"] / 1e9), info

    def _info(self, idx, q, speed, load, energy, penalty, out):
        ph = self.physics
        b = self._batch
        m = b.multiplier(idx)
        rate_now = out[:, 7] * m
        c = b.c[idx]
        fail = np.empty(idx.size, dtype=object)
        fail[:] = [FAILURE_NAMES[int(k)] for k in b.failure[idx]]
        nxt = np.empty(idx.size, dtype=object)
        nxt[:] = [FAILURE_NAMES[int(k)] for k in out[:, 6]]
        return {
            "operating_hours": b.hours[idx].copy(),
            "step_hours": out[:, 3].copy(),
            "speed_rpm": speed,
            "load_nm": load,
            "clearance_um": c * 1e6,
            "wear_volume_mm3": (c - b.c0[idx]) * self._area * 1e9,
            "wear_depth_um": (c - b.c0[idx]) * 1e6,
            "scar_depth_um": b.scar_depth(idx) * 1e6,
            "layer": np.array(b.layer_names(idx), dtype=object),
            "hmin_um": q["hmin"] * 1e6,
            "wear_rate_mm3_h": rate_now * 1e9,
            "wear_factor": m,
            "contamination": b.x[idx].copy(),
            "oil_age_h": np.mod(b.hours[idx], ph.oil_drain_h),
            "event_state": b.es[idx].copy(),
            "rul_h": out[:, 5].copy(),
            "failure_mode_next": nxt,
            "failure": fail,
            "energy_kwh": energy,
            "reward_energy": energy,
            "reward_failure": -penalty,
            "wear_acceleration": np.full(idx.size, ph.wear_acceleration),
            "stochastic": b.stochastic[idx].copy(),
        }

    def step(self, actions):
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        if self._closed_vec:
            raise RuntimeError("the environment is closed")
        n = self.num_envs
        ph = self.physics
        a = np.asarray(actions)
        if self.action_type == "continuous":
            a = np.asarray(a, dtype=np.float64).reshape(n, 2)
            if not np.all(np.isfinite(a)):
                raise ValueError(f"actions contain non-finite values: {a}")
        else:
            if not np.issubdtype(a.dtype, np.integer):
                raise ValueError(f"discrete actions must be integers, got dtype {a.dtype}")
            if np.any((a < 0) | (a > 8)):
                raise ValueError(f"discrete actions {a} out of range; allowed [0, 8]")
        speed, load = self._setpoints(a)
        done_prev = self._autoreset.copy()
        if done_prev.any():
            # NEXT_STEP auto-reset: these sub-envs reset now and ignore their action
            ridx = np.flatnonzero(done_prev)
            self._reset_units(ridx, None)
            mid = np.full(n, 4) if self.action_type == "discrete" else np.zeros((n, 2))
            s_mid, l_mid = self._setpoints(mid)
            speed = np.where(done_prev, s_mid, speed)
            load = np.where(done_prev, l_mid, load)
        idx = np.arange(n)
        live = np.flatnonzero(~done_prev)
        dead = np.flatnonzero(done_prev)
        q = self._respond(idx, speed, load)
        out = np.empty((n, 8))
        if live.size:
            u = np.stack([self._rngs[i].random(N_UNIFORMS) for i in live])
            out[live] = self._batch.advance(live, speed[live], load[live], u)
        if dead.size:
            # the reset observation of the single env: the state at the mid set-point
            out[dead] = self._batch.advance(
                dead, speed[dead], load[dead], np.zeros((dead.size, N_UNIFORMS)), dt=0.0,
                commit=False,
            )  # fmt: skip
        t_el = np.where(done_prev, 0.0, out[:, 3])
        energy = load * speed * math.pi / 30.0 * t_el / 1000.0
        terminated = (~done_prev) & (self._batch.failure > 0)
        penalty = np.where(terminated, ph.failure_penalty_kwh, 0.0)
        reward = energy - penalty
        self._elapsed = self._elapsed + (~done_prev)
        if self.max_episode_steps is not None:
            truncated = (~done_prev) & ~terminated & (self._elapsed >= self.max_episode_steps)
        else:
            truncated = np.zeros(n, dtype=bool)
        self._autoreset = terminated | truncated
        info = self._info(idx, q, speed, load, energy, penalty, out)
        obs = self._obs(idx, q, speed, load, info["wear_rate_mm3_h"] / 1e9)
        return obs, reward.astype(np.float64), terminated, truncated, info

    def close_extras(self, **kwargs):
        self._closed_vec = True
        self._template.close()
