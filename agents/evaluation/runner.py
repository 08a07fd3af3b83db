"""Reproducible rollouts of batched policies on a fixed list of units, per-unit KPIs.

A *unit* is the reset seed of an episode: ``env.reset(seed=s)`` draws the unit (its
clearance, oil, roughness, wear coefficient, structure) and, in a stochastic env, its
noise stream, so the same seed is the same unit for every policy. :class:`UnitRunner`
runs one episode per unit to termination or truncation and returns one row of KPIs per
unit (:data:`UNIT_COLUMNS`):

* ``energy_kwh``: energy delivered, the sum of ``info["energy_kwh"]`` [kWh];
* ``return_kwh``: the sum of rewards (energy less the failure penalty) [kWh];
* ``failed``: the episode terminated (a failure), ``failure`` its mode (``"none"``);
* ``life_h``: ``info["operating_hours"]`` at the end [h]; ``steps``.

Where the env id registers a ``vector_entry_point`` and the fidelity is the surrogate,
the units run together in the numpy-batched vector env (``gym.make_vec(...,
vectorization_mode="vector_entry_point")``, sub-env ``i`` reset with seed ``s0 + i``,
which reproduces the single env of seed ``s0 + i``); otherwise one single env runs them
in turn. Each sub-env counts only its first episode (the vector env auto-resets
finished sub-envs; their later steps are ignored).

A batched policy is an object with ``name``, ``start(env, unit_seeds)`` (called before
the first step of a batch, with the seeds of its units) and ``act(obs, info) ->
actions`` on a batch: ``obs`` of shape ``(n, n_obs)``, ``info`` a mapping of arrays of
length ``n``, ``actions`` of shape ``(n, 2)`` (normalised set-points). A policy whose
actions depend only on the unit's own observations and on its seed (all in this
package) gives the same per-unit result whatever the batch; :class:`SB3Policy` runs the
network on the whole batch, which is reproducible for the same list of units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = [
    "DEFAULT_ENV_ID",
    "UNIT_COLUMNS",
    "TRAJECTORY_COLUMNS",
    "UnitRunner",
    "SB3Policy",
    "failure_name",
]

#: Env id evaluated by default (the v1 env; tests pass v0 explicitly).
DEFAULT_ENV_ID = "bigend/BearingWear-v1"

#: Columns of the per-unit KPI table of :meth:`UnitRunner.run`.
UNIT_COLUMNS = (
    "unit_seed",
    "energy_kwh",
    "return_kwh",
    "failed",
    "failure",
    "life_h",
    "steps",
)

#: Columns of a recorded trajectory (row 0: the state after reset).
TRAJECTORY_COLUMNS = (
    "step",
    "operating_hours",
    "speed_rpm",
    "load_nm",
    "knock_ratio",
    "clearance_um",
    "reward",
    "energy_kwh",
)

#: Safety cap on the steps of one batch (the registrations' time limit is 1000).
MAX_STEPS = 10**6


def failure_name(value) -> str:
    """The failure mode as a string: ``"none"`` for v0's ``""`` and v1's ``None``."""
    if value is None:
        return "none"
    s = str(value)
    return s if s else "none"


def _batch_info(info: Mapping) -> dict:
    """A single env's ``info`` as a batch of one (numbers and strings only)."""
    out = {}
    for k, v in info.items():
        if isinstance(v, bool | int | float | np.number):
            out[k] = np.asarray([v])
        elif isinstance(v, str) or v is None:
            out[k] = np.asarray([failure_name(v) if k == "failure" else v], dtype=object)
    return out


def _traj_row(step, obs, info, i, reward, knock_index):
    def get(k):
        v = info.get(k)
        if v is None:
            return math.nan
        return float(np.asarray(v).reshape(-1)[i])

    return {
        "step": int(step),
        "operating_hours": get("operating_hours"),
        "speed_rpm": get("speed_rpm"),
        "load_nm": get("load_nm"),
        "knock_ratio": float(obs[i, knock_index]) if knock_index is not None else math.nan,
        "clearance_um": get("clearance_um"),
        "reward": float(reward),
        "energy_kwh": get("energy_kwh") if step else 0.0,
    }


def _check_seeds(unit_seeds) -> np.ndarray:
    s = np.asarray(list(unit_seeds))
    if s.ndim != 1 or s.size == 0 or not np.issubdtype(s.dtype, np.integer):
        raise ValueError(f"unit_seeds must be a non-empty sequence of integers, got {unit_seeds!r}")
    if np.any(s < 0):
        raise ValueError(f"unit_seeds must be >= 0, got min {int(s.min())}")
    if np.unique(s).size != s.size:
        raise ValueError("unit_seeds must not repeat a seed (a unit is evaluated once)")
    return s.astype(np.int64)


def _contiguous_runs(seeds: np.ndarray) -> list[np.ndarray]:
    """Split ``seeds`` into maximal runs ``s0, s0 + 1, ...`` (the vector env's seeding)."""
    cut = np.flatnonzero(np.diff(seeds) != 1) + 1
    return np.split(seeds, cut)


class UnitRunner:
    """Runs batched policies over units of one env configuration.

    Parameters
    ----------
    env_id : str
        Registered Gymnasium id.
    env_kwargs : mapping, optional
        Keyword arguments of ``gym.make`` / ``gym.make_vec``.
    vectorized : bool, optional
        Use the vector env (default: where the id has a ``vector_entry_point`` and
        ``env_kwargs["fidelity"]`` is ``"surrogate"`` or absent).
    max_batch : int
        Largest vector-env batch [units].
    """

    def __init__(
        self,
        env_id: str,
        env_kwargs: Mapping | None = None,
        *,
        vectorized: bool | None = None,
        max_batch: int = 1024,
    ):
        import gymnasium as gym

        import envs  # noqa: F401  (registers the ids)
        from simulator._validation import check_range

        if env_id not in gym.registry:
            known = sorted(k for k in gym.registry if k.startswith("bigend/"))
            raise ValueError(f"env_id={env_id!r} is not registered; registered: {known}")
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})
        spec = gym.registry[env_id]
        can_vec = spec.vector_entry_point is not None and (
            self.env_kwargs.get("fidelity", "surrogate") == "surrogate"
        )
        if vectorized is None:
            vectorized = can_vec
        elif vectorized and not can_vec:
            raise ValueError(
                f"vectorized=True needs a vector_entry_point and fidelity='surrogate'; "
                f"{env_id!r} with fidelity={self.env_kwargs.get('fidelity', 'surrogate')!r}"
            )
        self.vectorized = bool(vectorized)
        self.max_batch = int(check_range("max_batch", max_batch, 1, 100_000))
        self._vec = {}
        self._single = None

    # ------------------------------------------------------------------ envs
    def _vec_env(self, n):
        if n not in self._vec:
            import gymnasium as gym

            self._vec[n] = gym.make_vec(
                self.env_id,
                num_envs=n,
                vectorization_mode="vector_entry_point",
                **self.env_kwargs,
            )
        return self._vec[n]

    @property
    def physics(self):
        """The env's :class:`envs.EnvPhysics` (set-point ranges, limits)."""
        return self.single_env().unwrapped.physics

    def single_env(self):
        """The single env of this configuration (made once, kept)."""
        if self._single is None:
            import gymnasium as gym

            self._single = gym.make(self.env_id, **self.env_kwargs)
        return self._single

    def close(self) -> None:
        """Close every env made."""
        for v in self._vec.values():
            v.close()
        self._vec = {}
        if self._single is not None:
            self._single.close()
            self._single = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------ run
    def run(self, unit_seeds: Sequence[int], policy, *, trajectory_seeds=(), progress=False):
        """One episode of ``policy`` per unit.

        Parameters
        ----------
        unit_seeds : sequence of int
            Reset seeds of the units (distinct, >= 0).
        policy : batched policy
            See the module docstring.
        trajectory_seeds : sequence of int
            Units (a subset of ``unit_seeds``) whose trajectories are recorded.
        progress : bool
            tqdm bar over units.

        Returns
        -------
        (pandas.DataFrame, dict)
            The per-unit KPIs (:data:`UNIT_COLUMNS`, in the order of ``unit_seeds``) and
            ``{seed: trajectory DataFrame}`` (:data:`TRAJECTORY_COLUMNS`).
        """
        import pandas as pd

        seeds = _check_seeds(unit_seeds)
        want = {int(s) for s in trajectory_seeds}
        missing = want - set(seeds.tolist())
        if missing:
            raise ValueError(f"trajectory_seeds {sorted(missing)} are not in unit_seeds")
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=seeds.size, desc=f"{getattr(policy, 'name', 'policy')}", unit="unit")
        rows, trajs = [], {}
        try:
            if self.vectorized:
                batches = []
                for run in _contiguous_runs(seeds):
                    for k in range(0, run.size, self.max_batch):
                        batches.append(run[k : k + self.max_batch])
                for b in batches:
                    r, t = self._run_vector(b, policy, want)
                    rows.extend(r)
                    trajs.update(t)
                    if bar is not None:
                        bar.update(b.size)
            else:
                for s in seeds:
                    r, t = self._run_single(int(s), policy, want)
                    rows.extend(r)
                    trajs.update(t)
                    if bar is not None:
                        bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        df = pd.DataFrame(rows, columns=list(UNIT_COLUMNS))
        return df, trajs

    def _run_vector(self, seeds, policy, want):
        import pandas as pd

        n = seeds.size
        venv = self._vec_env(n)
        from agents.policies import knock_index

        knock = knock_index(venv)
        obs, info = venv.reset(seed=int(seeds[0]))
        policy.start(venv, seeds)
        energy = np.zeros(n)
        ret = np.zeros(n)
        life = np.zeros(n)
        steps = np.zeros(n, dtype=np.int64)
        failed = np.zeros(n, dtype=bool)
        failure = np.array(["none"] * n, dtype=object)
        done = np.zeros(n, dtype=bool)
        tpos = [i for i in range(n) if int(seeds[i]) in want]
        trows = {i: [_traj_row(0, obs, info, i, 0.0, knock)] for i in tpos}
        step = 0
        while not done.all():
            actions = policy.act(obs, info)
            obs, reward, term, trunc, info = venv.step(actions)
            step += 1
            live = ~done
            energy += np.where(live, np.asarray(info["energy_kwh"], dtype=float), 0.0)
            ret += np.where(live, reward, 0.0)
            life = np.where(live, np.asarray(info["operating_hours"], dtype=float), life)
            steps += live
            newly_failed = live & np.asarray(term, dtype=bool)
            failed |= newly_failed
            for i in np.flatnonzero(newly_failed):
                failure[i] = failure_name(info["failure"][i])
            for i in tpos:
                if live[i]:
                    trows[i].append(_traj_row(step, obs, info, i, reward[i], knock))
            done |= np.asarray(term, dtype=bool) | np.asarray(trunc, dtype=bool)
            if step >= MAX_STEPS:
                raise RuntimeError(f"{n} units still running after {MAX_STEPS} steps")
        rows = [
            {
                "unit_seed": int(seeds[i]),
                "energy_kwh": float(energy[i]),
                "return_kwh": float(ret[i]),
                "failed": bool(failed[i]),
                "failure": str(failure[i]),
                "life_h": float(life[i]),
                "steps": int(steps[i]),
            }
            for i in range(n)
        ]
        trajs = {
            int(seeds[i]): pd.DataFrame(trows[i], columns=list(TRAJECTORY_COLUMNS)) for i in tpos
        }
        return rows, trajs

    def _run_single(self, seed, policy, want):
        import pandas as pd

        env = self.single_env()
        from agents.policies import knock_index

        knock = knock_index(env)
        obs, info = env.reset(seed=seed)
        policy.start(env, np.array([seed], dtype=np.int64))
        energy = ret = 0.0
        steps = 0
        failed = False
        failure = "none"
        rec = seed in want
        trows = [_traj_row(0, obs[None], info, 0, 0.0, knock)] if rec else None
        while True:
            a = policy.act(np.asarray(obs)[None], _batch_info(info))
            obs, reward, term, trunc, info = env.step(np.asarray(a)[0])
            steps += 1
            energy += float(info["energy_kwh"])
            ret += float(reward)
            if rec:
                trows.append(_traj_row(steps, np.asarray(obs)[None], info, 0, reward, knock))
            if term:
                failed = True
                failure = failure_name(info.get("failure"))
            if term or trunc:
                break
            if steps >= MAX_STEPS:
                raise RuntimeError(f"unit {seed} still running after {MAX_STEPS} steps")
        row = {
            "unit_seed": seed,
            "energy_kwh": energy,
            "return_kwh": ret,
            "failed": failed,
            "failure": failure,
            "life_h": float(info["operating_hours"]),
            "steps": steps,
        }
        trajs = {seed: pd.DataFrame(trows, columns=list(TRAJECTORY_COLUMNS))} if rec else {}
        return [row], trajs


class SB3Policy:
    """A stable-baselines3 model as a batched policy (the training observation pipeline).

    Parameters
    ----------
    model : stable_baselines3 BaseAlgorithm
        Any SB3 or sb3-contrib model; recurrent ones (``RecurrentPPO``) keep their
        hidden state per unit, cleared at :meth:`start`.
    vecnormalize : VecNormalize, optional
        Observation statistics (only ``normalize_obs`` is used; they are not updated).
    deterministic : bool
        Deterministic actions (the protocol's).
    name : str, optional
    frame_stack : int, optional
        Stack the last ``frame_stack`` normalised observations as ``VecFrameStack``
        does in training (oldest first along the last axis, zeros before the first).
    action_table : array_like, optional
        ``(n, 2)`` normalised set-points: the model's discrete action ``k`` is row ``k``
        (a run trained with ``agents.policies.SetpointGridActions``).
    pipeline : agents.policies.BatchPipeline, optional
        The run's env wrappers as batch maps (observation before normalisation, action
        after the model), bound to the env at :meth:`start`; it replaces
        ``action_table`` when given. A run trained with
        :class:`agents.policies.ProbeThenCommit` probes: each unit runs the probe
        set-point for the probe's steps, the model sees the mean of the observations after
        them (or its AE bin's one-hot: :func:`agents.policies.commit_observation`, as the
        wrapper does) once, and the unit
        holds the model's action from then on.
    """

    def __init__(
        self, model, vecnormalize=None, *, deterministic=True, name=None,
        frame_stack=None, action_table=None, pipeline=None,
    ):  # fmt: skip
        self.model = model
        self.vecnormalize = vecnormalize
        self.deterministic = bool(deterministic)
        self.name = name or type(model).__name__.lower()
        self.frame_stack = None if frame_stack is None else int(frame_stack)
        self.action_table = (
            None if action_table is None else np.asarray(action_table, dtype=np.float32)
        )
        self.pipeline = None if pipeline is None or pipeline.empty else pipeline
        if self.pipeline is not None:
            self.action_table = None
        self._state = None
        self._start = None
        self._stack = None
        self.probe = None

    def start(self, env, unit_seeds) -> None:
        if self.pipeline is not None:
            self.pipeline.bind(env)
            if self.pipeline.commit is not None and self.frame_stack is not None:
                raise ValueError("a ProbeThenCommit run cannot also stack frames")
        self._state = None
        self._start = np.ones(len(unit_seeds), dtype=bool)
        self._stack = None
        #: the probe-then-commit state of a ProbeThenCommit run
        #: (:class:`agents.policies.ProbeCommitBatch`: ``mean``, ``held``), else None
        self.probe = None
        if self.pipeline is not None and self.pipeline.commit is not None:
            from agents.policies import ProbeCommitBatch

            self.probe = ProbeCommitBatch(*self.pipeline.commit, self._commit)
            self.probe.start(len(unit_seeds))

    def _stacked(self, x):
        if self.frame_stack is None:
            return x
        n, d = x.shape
        if self._stack is None:
            self._stack = np.zeros((n, self.frame_stack * d), dtype=x.dtype)
        self._stack = np.roll(self._stack, -d, axis=1)
        self._stack[:, -d:] = x
        return self._stack

    def _predict(self, x):
        if self.vecnormalize is not None:
            x = self.vecnormalize.normalize_obs(x)
        action, self._state = self.model.predict(
            x, state=self._state, episode_start=self._start, deterministic=self.deterministic
        )
        return self.pipeline.action(action)

    def _commit(self, idx, mean):
        from agents.policies import commit_observation

        self._start = np.ones(idx.size, dtype=bool)
        return self._predict(commit_observation(mean, self.pipeline.ae_bins, np.float32))

    def act(self, obs, info=None):
        x = np.asarray(obs, dtype=np.float32)
        if self.probe is not None:
            return self.probe.act(x)
        if self.pipeline is not None:
            x = self.pipeline.observation(x, info)
        if self.vecnormalize is not None:
            x = self.vecnormalize.normalize_obs(x)
        x = self._stacked(x)
        action, state = self.model.predict(
            x, state=self._state, episode_start=self._start, deterministic=self.deterministic
        )
        self._state = state
        self._start = np.zeros(x.shape[0], dtype=bool)
        if self.pipeline is not None:
            action = self.pipeline.action(action)
        elif self.action_table is not None:
            action = self.action_table[np.asarray(action, dtype=np.int64).reshape(-1)]
        return action
