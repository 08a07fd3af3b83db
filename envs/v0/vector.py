"""Numpy-batched surrogate of ``bigend/BearingWear-v0``.

``gym.make_vec("bigend/BearingWear-v0", num_envs=N, vectorization_mode="vector_entry_point")``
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

from simulator.vibration.features import FEATURE_NAMES

from ..response import surrogate_response
from .backend import EnvPhysics, sample_unit

__all__ = ["BearingWearVectorEnv", "surrogate_response"]

_I_SPEED = FEATURE_NAMES.index("speed_rpm")
_I_LOAD = FEATURE_NAMES.index("load_nm")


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

    def _reset_units(self, idx, options):
        for i in idx:
            u = sample_unit(self._rngs[i], options)
            self._c0[i] = u.clearance0
            self._mu[i] = u.viscosity
            self._sigma[i] = u.roughness
            self._mult[i] = u.wear_multiplier
            self._vol[i] = 0.0
            self._hours[i] = float(options.get("operating_hours", 0.0)) if options else 0.0
            self._elapsed[i] = 0

    def _respond(self, idx, speed, load):
        c = self._c0[idx] + self._vol[idx] / self._area
        q = np.empty((idx.size, 5))
        q[:, 0] = speed
        q[:, 1] = load
        q[:, 2] = np.log(c)
        q[:, 3] = self._mu[idx]
        q[:, 4] = np.log(self._sigma[idx])
        if not hasattr(self.table, "_packed"):
            self.table._pack()
        return surrogate_response(self.table, q, self._mult[idx], [self._rngs[i] for i in idx])

    def _obs(self, idx, q, speed, load):
        if self.obs_mode == "features":
            lo, hi = self.single_observation_space.low, self.single_observation_space.high
            return np.clip(q["features"], lo, hi).astype(np.float32)
        ph = self.physics
        c = self._c0[idx] + self._vol[idx] / self._area
        v = np.stack(
            [
                c * 1e6,
                self._vol[idx] * 1e9,
                q["hmin"] * 1e6,
                q["wear_rate"] * 1e9 * 3600 * ph.wear_acceleration,
                self._mu[idx] * 1e3,
                self._sigma[idx] * 1e6,
                self._mult[idx],
                self._c0[idx] * 1e6,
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
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"got {len(seeds)} seeds for {n} environments")
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._c0 = np.empty(n)
        self._mu = np.empty(n)
        self._sigma = np.empty(n)
        self._mult = np.empty(n)
        self._vol = np.zeros(n)
        self._hours = np.zeros(n)
        idx = np.arange(n)
        self._reset_units(idx, dict(options) if options else None)
        mid = np.full(n, 4) if self.action_type == "discrete" else np.zeros((n, 2))
        speed, load = self._setpoints(mid)
        q = self._respond(idx, speed, load)
        self._autoreset[:] = False
        return self._obs(idx, q, speed, load), self._info(
            idx, q, speed, load, np.zeros(n), np.zeros(n), np.array([""] * n)
        )

    def _info(self, idx, q, speed, load, energy, penalty, failure):
        ph = self.physics
        c = self._c0[idx] + self._vol[idx] / self._area
        climit = ph.clearance_limit_ratio * self._c0[idx]
        rate_h = q["wear_rate"] * 3600.0 * ph.wear_acceleration
        remaining = np.maximum(climit - c, 0.0) * self._area
        with np.errstate(divide="ignore", invalid="ignore"):
            rul = np.where(rate_h > 0, remaining / np.where(rate_h > 0, rate_h, 1.0), np.inf)
        es = np.clip(1.0 - (c - self._c0[idx]) / (climit - self._c0[idx]), 0.0, 1.0)
        return {
            "clearance_um": c * 1e6,
            "wear_volume_mm3": self._vol[idx] * 1e9,
            "hmin_um": q["hmin"] * 1e6,
            "wear_rate_mm3_h": rate_h * 1e9,
            "operating_hours": self._hours[idx].copy(),
            "energy_kwh": energy,
            "event_state": es,
            "rul_h": np.minimum(rul, 1e9),
            "speed_rpm": speed,
            "load_nm": load,
            "reward_energy": energy,
            "reward_failure": -penalty,
            "failure": failure,
        }

    def step(self, actions):
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        ph = self.physics
        speed, load = self._setpoints(actions)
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
        q = self._respond(idx, speed, load)
        dt = ph.hours_per_step * 3600.0
        live = ~done_prev
        self._vol = self._vol + np.where(live, q["wear_rate"] * ph.wear_acceleration * dt, 0.0)
        self._hours = self._hours + np.where(live, ph.hours_per_step, 0.0)
        energy = np.where(live, load * speed * math.pi / 30.0 * ph.hours_per_step / 1000.0, 0.0)
        c = self._c0 + self._vol / self._area
        fail_c = c >= ph.clearance_limit_ratio * self._c0
        fail_h = q["hmin"] < ph.seizure_hmin
        terminated = live & (fail_c | fail_h)
        failure = np.where(
            terminated & fail_c, "clearance_limit", np.where(terminated, "film_collapse", "")
        )
        penalty = np.where(terminated, ph.failure_penalty_kwh, 0.0)
        reward = energy - penalty
        self._elapsed = self._elapsed + live
        if self.max_episode_steps is not None:
            truncated = live & ~terminated & (self._elapsed >= self.max_episode_steps)
        else:
            truncated = np.zeros(n, dtype=bool)
        self._autoreset = terminated | truncated
        obs = self._obs(idx, q, speed, load)
        info = self._info(idx, q, speed, load, energy, penalty, failure)
        return obs, reward.astype(np.float64), terminated, truncated, info

    def close_extras(self, **kwargs):
        self._template.close()
