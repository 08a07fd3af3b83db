"""Probe-then-commit training on the numpy-batched vector env: one decision per unit.

A run whose ``env_wrapper`` starts with :class:`agents.policies.ProbeThenCommit` is a
contextual bandit: each episode is one unit's whole life (hundreds of env steps) and
one action, so stepping single envs through whole lives is slow.
:class:`CommitVecEnv` runs ``n_envs`` units at once in the vector env through
:class:`agents.evaluation.runner.UnitRunner` (the measured training rate is the budget
table of ``experiments/results/rl-commit/README.md``), with the same observations,
actions and returns as the wrapped single env of the same reset seed (tested bit for
bit).

Units. The training units of a commit run are explicit reset seeds, consecutive from
``COMMIT_SEED_START + seed * COMMIT_SEEDS_PER_RUN``: disjoint from the protocol's
baseline-tuning, validation and held-out ranges (``agents.evaluation.protocol``) and
from every other training seed's, and the same units in the same order whatever
``n_envs`` (a unit's result depends on its seed and its action only).

Each :meth:`CommitVecEnv.step_wait` runs the batch's units to the end of their lives
with the committed actions (the probe rerun first: the env is seeded, so the probe
readings repeat exactly; checked), then draws the next batch and runs its probe (a
runner truncated after the probe), whose mean observations are the next observation
(offset by the wrapper's training-time AE reading error, if it has one, drawn from the
same per-unit generator as the wrapper's: ``agents.policies.probe_error_rng``; the
one-hot of the AE bin where the wrapper bins the reading:
``agents.policies.commit_observation``); the
rewards are the lives' returns less the wrapper's training-time ``failure_price_kwh``
where a life failed (``agents.policies.priced_return``, the wrapper's function).
A unit that ends within the probe (a failure in its first ``probe_steps`` steps) returns
its probe return whatever the action; its observation sums readings of the vector env's
next episode after its end (the single wrapper's averages the readings it had), which
is harmless: its reward does not depend on the action. Every sub-env is done at every
step (``terminated``); ``info`` carries the Monitor's ``episode`` record (return,
length), ``energy_kwh`` (the life's energy), ``operating_hours``, ``failure`` and
``unit_seed``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

#: ``CommitVecEnv`` is built on first access (module ``__getattr__``)
__all__ = ["COMMIT_SEED_START", "COMMIT_SEEDS_PER_RUN", "CommitVecEnv", "commit_units"]  # noqa: F822

#: First reset seed of the commit runs' training units (above every protocol range:
#: held-out units are ``1_000_000 + k``, ``k`` < 10**6).
COMMIT_SEED_START = 2_000_000
#: Training units reserved per training seed.
COMMIT_SEEDS_PER_RUN = 10_000_000


def commit_units(seed: int, start: int, n: int) -> list[int]:
    """Reset seeds of units ``start .. start + n - 1`` of training seed ``seed``."""
    if start + n > COMMIT_SEEDS_PER_RUN:
        raise ValueError(
            f"a commit run has {COMMIT_SEEDS_PER_RUN} training units; asked for units "
            f"{start}..{start + n - 1}"
        )
    base = COMMIT_SEED_START + int(seed) * COMMIT_SEEDS_PER_RUN
    return list(range(base + int(start), base + int(start) + int(n)))


def _vec_env_class():
    from stable_baselines3.common.vec_env import VecEnv

    class CommitVecEnv(VecEnv):
        """``n_envs`` units at a time, one probe-then-commit decision each.

        Parameters
        ----------
        env_id : str
            A registered id with a ``vector_entry_point``.
        env_kwargs : mapping
            Env keyword arguments (``fidelity`` must be the surrogate).
        n_envs : int
            Units per batch.
        pipeline : agents.policies.BatchPipeline
            The run's wrappers; :class:`agents.policies.ProbeThenCommit` first, and no
            observation wrapper (the pipeline refuses one).
        seed : int
            Training seed: which block of training units (:func:`commit_units`).
        """

        def __init__(self, env_id, env_kwargs: Mapping, n_envs: int, pipeline, seed: int):
            from gymnasium import spaces

            from agents.evaluation.runner import UnitRunner

            kw = dict(env_kwargs or {})
            self._runner = UnitRunner(env_id, kw, vectorized=True)
            self._pipeline = pipeline
            single = self._runner.single_env()
            pipeline.bind(single)
            if pipeline.commit is None:
                raise ValueError(
                    "CommitVecEnv needs agents.policies.ProbeThenCommit in the wrappers"
                )
            probe, m = pipeline.commit
            # the probe, then the commit's first step
            probe_kw = {**kw, "max_episode_steps": m + 1}
            self._probe_runner = UnitRunner(env_id, probe_kw, vectorized=True)
            if pipeline.action_table is not None:
                act_space = spaces.Discrete(len(pipeline.action_table))
            else:
                act_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
            self.render_mode = None  # read by VecEnv.__init__ (nothing renders)
            obs_space = single.observation_space
            if pipeline.ae_bins is not None:
                from agents.policies import commit_observation_space

                obs_space = commit_observation_space(pipeline.ae_bins)
            super().__init__(int(n_envs), obs_space, act_space)
            self._seed = int(seed)
            self._next = 0  # units drawn so far
            self._seeds = None
            self._obs = None
            self._actions = None

        # -------------------------------------------------------------- batches
        def _probe(self, seeds):
            from agents.policies import ProbeCommitBatch

            pol = _Batched(ProbeCommitBatch(*self._pipeline.commit, self._hold_probe))
            self._probe_runner.run(seeds, pol)
            return pol.probe.mean

        def _hold_probe(self, idx, mean):
            return np.tile(self._pipeline.commit[0], (idx.size, 1))

        def _draw(self):
            self._seeds = commit_units(self._seed, self._next, self.num_envs)
            self._next += self.num_envs
            self._mean = self._probe(self._seeds)
            mean = self._mean
            err = self._pipeline.reading_error
            if err is not None:
                from agents.policies import add_reading_error, probe_error_rng

                mean = add_reading_error(mean, [probe_error_rng(s) for s in self._seeds], err)
            from agents.policies import commit_observation

            # NaN only where every unit of the batch ended within the probe (the probe
            # runner then stops before the means): such a unit's action has no effect
            mean = np.nan_to_num(mean, nan=0.0)
            return commit_observation(mean, self._pipeline.ae_bins, self.observation_space.dtype)

        def reset(self):
            self._obs = self._draw()
            return self._obs.copy()

        def step_async(self, actions):
            self._actions = np.asarray(actions)

        def step_wait(self):
            from agents.policies import ProbeCommitBatch

            env_a = np.asarray(self._pipeline.action(self._actions), dtype=np.float32)
            pol = _Batched(ProbeCommitBatch(self._pipeline.commit[0], self._pipeline.commit[1],
                                            lambda idx, mean: env_a[idx]))  # fmt: skip
            df, _ = self._runner.run(self._seeds, pol)
            if not np.array_equal(pol.probe.mean, self._mean, equal_nan=True):
                raise RuntimeError("the probe readings differ between runs: the env is not seeded")
            from agents.policies import priced_return

            ret = priced_return(
                df["return_kwh"].to_numpy(dtype=np.float64),
                df["failed"].to_numpy(dtype=bool),
                self._pipeline.failure_price,
            )
            rewards = ret.astype(np.float32)
            obs_old = self._obs
            infos = []
            for i, r in enumerate(df.itertuples()):
                infos.append(
                    {
                        "episode": {"r": float(ret[i]), "l": int(r.steps), "t": 0.0},
                        "energy_kwh": float(r.energy_kwh),
                        "operating_hours": float(r.life_h),
                        "failure": None if r.failure == "none" else str(r.failure),
                        "unit_seed": int(r.unit_seed),
                        "terminal_observation": obs_old[i].copy(),
                        "TimeLimit.truncated": False,
                    }
                )
            self._obs = self._draw()
            dones = np.ones(self.num_envs, dtype=bool)
            return self._obs.copy(), rewards, dones, infos

        # -------------------------------------------------------------- VecEnv API
        def close(self):
            self._runner.close()
            self._probe_runner.close()

        def get_attr(self, attr_name, indices=None):
            return [getattr(self, attr_name)] * len(self._indices(indices))

        def set_attr(self, attr_name, value, indices=None):
            setattr(self, attr_name, value)

        def env_method(self, method_name, *args, indices=None, **kwargs):
            raise NotImplementedError(f"CommitVecEnv has no sub-env to call {method_name!r} on")

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * len(self._indices(indices))

        def _indices(self, indices):
            if indices is None:
                return range(self.num_envs)
            return [indices] if isinstance(indices, int) else list(indices)

    CommitVecEnv.__module__ = __name__
    CommitVecEnv.__qualname__ = "CommitVecEnv"
    return CommitVecEnv


class _Batched:
    """A :class:`agents.policies.ProbeCommitBatch` as the runner's batched policy."""

    name = "probe_commit"

    def __init__(self, probe):
        self.probe = probe

    def start(self, env, unit_seeds):
        self.probe.start(len(unit_seeds))

    def act(self, obs, info=None):
        return self.probe.act(obs)


def __getattr__(name):
    # stable_baselines3 is imported on first use only (the CLI parser stays light)
    if name == "CommitVecEnv":
        cls = _vec_env_class()
        globals()[name] = cls
        return cls
    raise AttributeError(name)
