"""Train a stable-baselines3 agent on ``bigend/BearingWear-v1`` and compare it to baselines.

A thin shim in the rl-zoo3 manner: hyperparameters come from
``agents/hyperparams/<algo>.yml`` keyed by env id; the env is a ``make_vec_env`` of
``Monitor``-wrapped single envs (``info_keywords`` :data:`INFO_KEYWORDS`) under
``VecNormalize``. :func:`train` writes to ``out_dir``

* ``model.zip`` (the SB3 model), ``vecnormalize.pkl`` (the normalisation statistics,
  reloaded for evaluation), ``episodes.csv`` (every training episode: return, energy,
  failure, life), ``monitor/`` (SB3 Monitor logs) and last ``config.yml`` (algorithm,
  env id, seed, the hyperparameters and env kwargs used, versions): each file written
  atomically, so a folder with ``config.yml`` holds a complete run.

:func:`evaluate` runs the trained agent (deterministic) and the baselines of
:mod:`agents.policies` on the same units (reset seeds ``seed, seed + 1, ...``) and
reports mean return, mean energy, failure rate and mean life for each.

``EpisodeStatsCallback`` (an SB3 ``BaseCallback``: training-episode energy, failure rate
and life, logged at each rollout end) is built on first access of the attribute:
``torch`` and ``stable_baselines3`` are imported inside the functions, so building the
CLI parser (``add_train_parser``) stays light.
"""

from __future__ import annotations

import ast
import functools
import json
import math
import os
from collections import deque
from collections.abc import Mapping
from pathlib import Path

__all__ = [
    "ALGOS",
    "INFO_KEYWORDS",
    "load_hyperparams",
    "train",
    "evaluate",
    "load_agent",
    "AgentPolicy",
    "add_train_parser",
    "cmd_train",
]

#: Algorithms by name (stable_baselines3 class names, and sb3-contrib's ``RecurrentPPO``
#: as ``recurrentppo``); each needs ``hyperparams/<name>.yml`` or an explicit
#: ``hyperparams_path``.
ALGOS = ("ppo", "a2c", "sac", "recurrentppo")

#: Named variants: a hyperparameters file ``hyperparams/<variant>.yml`` trained with the
#: algorithm class of the base name (its runs are grouped under the variant's name).
#: ``ppo_framestack``: PPO on the last 4 normalised observations (rl-zoo3's
#: ``frame_stack``), the frame-stacked variant for the partial observability.
#: ``ppo_residual`` / ``sac_residual``: residual set-points around the best constant
#: (:class:`agents.policies.ResidualSetpointActions`) with the mission clock in the
#: observation (:class:`agents.policies.ServiceHoursObservation`).
#: ``ppo_commit``: probe, then commit (:class:`agents.policies.ProbeThenCommit`): PPO on
#: one decision per unit, the set-point for its life, from the mean probe observation.
#: ``ppo_commit_grid``: the same decision over the 5 x 5 set-point grid
#: (:class:`agents.policies.SetpointGridActions`, the grid the AE rule chooses from).
#: ``ppo_commit_grid_noise``: ``ppo_commit_grid`` trained with an error on the probe's AE
#: reading, sized from the surrogate-vs-full difference on the training units.
#: ``ppo_commit_grid_risk``: ``ppo_commit_grid_noise`` with a failure priced at a further
#: 80,000 kWh in training (a risk-averse objective; evaluation scores the env's return).
#: ``ppo_commit_binned``: ``ppo_commit_grid`` seeing only the AE rule's bin of the probe
#: reading (a one-hot; the rule's edges), the grid point of each bin learned.
VARIANTS = {
    "ppo_framestack": "ppo", "ppo_residual": "ppo", "sac_residual": "sac", "ppo_commit": "ppo",
    "ppo_commit_grid": "ppo", "ppo_commit_grid_noise": "ppo", "ppo_commit_grid_risk": "ppo",
    "ppo_commit_binned": "ppo",
}  # fmt: skip

#: Env wrappers allowed in a file's ``env_wrapper`` (rl-zoo3's key), by import path.
ENV_WRAPPERS = (
    "agents.policies.SetpointGridActions",
    "agents.policies.ResidualSetpointActions",
    "agents.policies.ServiceHoursObservation",
    "agents.policies.ProbeThenCommit",
)

#: ``info`` entries the Monitor records at each episode end.
INFO_KEYWORDS = ("clearance_um", "wear_volume_mm3", "operating_hours", "failure")

#: rl-zoo3 keys that are not algorithm arguments, and those this shim does not support.
_ZOO_KEYS = (
    "n_timesteps", "policy", "n_envs", "normalize", "env_kwargs", "env_wrapper", "frame_stack",
)  # fmt: skip
_UNSUPPORTED = ("callback", "vec_env_wrapper", "normalize_kwargs")

HYPERPARAMS_DIR = Path(__file__).with_name("hyperparams")

MODEL_FILE = "model.zip"
VECNORM_FILE = "vecnormalize.pkl"
CONFIG_FILE = "config.yml"
EPISODES_FILE = "episodes.csv"
EVALUATIONS_FILE = "evaluations.csv"

#: First reset seed of the validation units of the periodic evaluation during training
#: (``eval_freq``): seeds ``EVAL_SEED_START .. + eval_units - 1``, disjoint from the
#: protocol's baseline-tuning and held-out ranges (``agents.evaluation.protocol``).
EVAL_SEED_START = 500_000

#: Columns of ``evaluations.csv``.
EVALUATION_COLUMNS = (
    "timesteps",
    "energy_kwh_mean",
    "energy_kwh_iqm",
    "return_kwh_mean",
    "failure_rate",
    "life_h_mean",
    "n_units",
)


# ---------------------------------------------------------------------- hyperparameters
def load_hyperparams(algo: str = "ppo", env_id: str | None = None, path=None) -> dict:
    """The hyperparameter block of ``env_id`` in an rl-zoo3 YAML file.

    Parameters
    ----------
    algo : str
        Algorithm name; the default file is ``agents/hyperparams/<algo>.yml``.
    env_id : str, optional
        Key of the block (default ``bigend/BearingWear-v1``, :data:`envs.ENV_ID`).
    path : str or path-like, optional
        YAML file to read instead of the packaged one.
    """
    import yaml

    from envs import ENV_ID

    env_id = env_id or ENV_ID
    path = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise ValueError(
            f"hyperparams file {str(path)!r} for algo={algo!r} does not exist (packaged: "
            f"{sorted(p.stem for p in HYPERPARAMS_DIR.glob('*.yml'))}; pass hyperparams_path)"
        )
    with open(path) as fh:
        doc = yaml.safe_load(fh) or {}
    if not isinstance(doc, Mapping) or env_id not in doc:
        keys = sorted(doc) if isinstance(doc, Mapping) else []
        raise ValueError(f"env_id={env_id!r} is not a key of {str(path)!r}; keys: {keys}")
    hp = dict(doc[env_id])
    bad = sorted(set(hp) & set(_UNSUPPORTED))
    if bad:
        raise ValueError(f"hyperparams key(s) {bad} of {str(path)!r} are not supported here")
    return hp


_NN = ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid", "Identity")


def _literal(node):
    """Safe evaluation of rl-zoo3's ``"dict(...)"`` strings: literals, dict(), nn.X."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ValueError("policy_kwargs: dict(...) takes keyword arguments only")
        return {kw.arg: _literal(kw.value) for kw in node.keywords}
    if isinstance(node, ast.Attribute) and node.attr in _NN:
        import torch.nn as nn

        return getattr(nn, node.attr)
    if isinstance(node, ast.List | ast.Tuple):
        vals = [_literal(v) for v in node.elts]
        return vals if isinstance(node, ast.List) else tuple(vals)
    if isinstance(node, ast.Dict):
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values, strict=True)}
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return -_literal(node.operand)
    raise ValueError(f"policy_kwargs: unsupported expression {ast.unparse(node)!r}")


def _parse_mapping(name, value) -> dict:
    if value is None:
        return {}
    if isinstance(value, str):
        try:
            value = _literal(ast.parse(value, mode="eval").body)
        except SyntaxError:
            raise ValueError(f"{name}={value!r} is not a mapping or 'dict(...)' string") from None
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping, got {value!r}")
    return dict(value)


def _policy_kwargs(value) -> dict:
    out = _parse_mapping("policy_kwargs", value)
    act = out.get("activation_fn")
    if isinstance(act, str):
        import torch.nn as nn

        by_lower = {n.lower(): n for n in _NN}
        name = by_lower.get(act.split(".")[-1].lower())
        if name is None:
            raise ValueError(f"policy_kwargs.activation_fn={act!r}; allowed: {list(_NN)}")
        out["activation_fn"] = getattr(nn, name)
    return out


def _schedule(name, value):
    """rl-zoo3's ``lin_<v>`` linear schedules; numbers pass through."""
    if isinstance(value, str) and value.startswith("lin_"):
        v0 = float(value[4:])
        return lambda progress_remaining: progress_remaining * v0
    if isinstance(value, str):
        raise ValueError(f"{name}={value!r}: a number or 'lin_<value>' expected")
    return value


def _normalize_kwargs(value) -> dict | None:
    """VecNormalize kwargs of rl-zoo3's ``normalize`` (bool, mapping or its string form)."""
    if value is None or value is False:
        return None
    if value is True:
        return {}
    if isinstance(value, str):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            raise ValueError(f"normalize={value!r} is not a bool or a mapping") from None
        return _normalize_kwargs(value)
    if isinstance(value, Mapping):
        allowed = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
        bad = sorted(set(value) - allowed)
        if bad:
            raise ValueError(f"normalize key(s) {bad} not allowed; allowed: {sorted(allowed)}")
        return dict(value)
    raise ValueError(f"normalize={value!r} is not a bool or a mapping")


def _env_wrappers(value) -> list[tuple[str, dict]]:
    """rl-zoo3's ``env_wrapper`` (a path, a ``{path: kwargs}`` mapping or a list of
    them) as ``[(path, kwargs), ...]``; only :data:`ENV_WRAPPERS` are allowed."""
    if value is None:
        return []
    items = value if isinstance(value, list) else [value]
    out = []
    for it in items:
        if isinstance(it, str):
            path, kw = it, {}
        elif isinstance(it, Mapping) and len(it) == 1:
            path, kw = next(iter(it.items()))
            kw = dict(kw or {})
        else:
            raise ValueError(f"env_wrapper={value!r}: a path, {{path: kwargs}} or a list of them")
        if path not in ENV_WRAPPERS:
            raise ValueError(f"env_wrapper={path!r} is not allowed; allowed: {list(ENV_WRAPPERS)}")
        out.append((path, kw))
    return out


def _wrapper_class(wrappers):
    """A ``wrapper_class`` for ``make_vec_env`` applying ``wrappers`` in order, or None."""
    if not wrappers:
        return None
    import importlib

    classes = []
    for path, kw in wrappers:
        mod, _, name = path.rpartition(".")
        classes.append((getattr(importlib.import_module(mod), name), kw))

    def wrap(env):
        for cls, kw in classes:
            env = cls(env, **kw)
        return env

    return wrap


def _check_int(name, value, lo, hi):
    import numbers

    from simulator._validation import check_range

    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Integral)
        and not (isinstance(value, float) and value.is_integer())
    ):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    check_range(name, value, lo, hi)
    return int(value)


# ---------------------------------------------------------------------- callback
@functools.cache
def _episode_stats_callback_class():
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeStatsCallback(BaseCallback):
        """Per-episode energy, failure and life of the training episodes, logged.

        Accumulates ``info["energy_kwh"]`` of every sub-env and, at each episode end
        (the Monitor's ``info["episode"]``), records the return, length, energy, failure
        mode and operating hours. At each rollout end it logs, over the last ``window``
        episodes, ``bigend/ep_energy_kwh_mean``, ``bigend/failure_rate`` and
        ``bigend/life_h_mean``. ``self.episodes`` keeps every episode.
        """

        def __init__(self, window: int = 100, progress: bool = False, verbose: int = 0):
            super().__init__(verbose)
            self.window = int(window)
            self.progress = progress
            self.episodes: list[dict] = []
            self._recent = deque(maxlen=self.window)
            self._energy = None
            self._bar = None

        def _on_training_start(self) -> None:
            import numpy as np

            self._energy = np.zeros(self.training_env.num_envs)
            if self.progress:
                from tqdm import tqdm

                total = self.locals.get("total_timesteps")
                self._bar = tqdm(total=total, desc="training", unit="step", dynamic_ncols=True)

        def _on_step(self) -> bool:
            infos = self.locals["infos"]
            dones = self.locals["dones"]
            for i, info in enumerate(infos):
                self._energy[i] += float(info.get("energy_kwh", 0.0))
                if dones[i] and "episode" in info:
                    ep = info["episode"]
                    # v1 reports None before a failure, v0 an empty string
                    failure = info.get("failure") or ""
                    failure = str(failure)
                    rec = {
                        "timesteps": int(self.num_timesteps),
                        "env": i,
                        "return_kwh": float(ep["r"]),
                        "length": int(ep["l"]),
                        "energy_kwh": float(self._energy[i]),
                        "failure": failure or "none",
                        "failed": bool(failure),
                        "life_h": float(info.get("operating_hours", math.nan)),
                        "clearance_um": float(info.get("clearance_um", math.nan)),
                    }
                    self.episodes.append(rec)
                    self._recent.append(rec)
                    self._energy[i] = 0.0
            if self._bar is not None:
                self._bar.update(self.training_env.num_envs)
            return True

        def _on_rollout_end(self) -> None:
            if not self._recent:
                return
            n = len(self._recent)
            self.logger.record(
                "bigend/ep_energy_kwh_mean", sum(r["energy_kwh"] for r in self._recent) / n
            )
            self.logger.record("bigend/failure_rate", sum(r["failed"] for r in self._recent) / n)
            self.logger.record("bigend/life_h_mean", sum(r["life_h"] for r in self._recent) / n)
            self.logger.record("bigend/episodes", len(self.episodes))

        def _on_training_end(self) -> None:
            if self._bar is not None:
                self._bar.close()
                self._bar = None

    EpisodeStatsCallback.__module__ = __name__
    EpisodeStatsCallback.__qualname__ = "EpisodeStatsCallback"
    return EpisodeStatsCallback


@functools.cache
def _periodic_eval_callback_class():
    from stable_baselines3.common.callbacks import BaseCallback

    class PeriodicEvalCallback(BaseCallback):
        """Deterministic evaluation on fixed validation units every ``eval_freq`` steps.

        The model acts deterministically, on observations normalised with the training
        VecNormalize's current statistics (not updated by the evaluation; frame stack and
        set-point grid as in training), on units
        ``eval_seed .. eval_seed + n_units - 1`` of the training env id and kwargs (the
        batched vector env where it applies: :class:`agents.evaluation.runner.UnitRunner`).
        Each evaluation appends a row of :data:`EVALUATION_COLUMNS` to ``self.rows`` and
        rewrites ``path`` atomically; one more runs at the end of training.
        """

        def __init__(
            self, env_id, env_kwargs, eval_freq, n_units, eval_seed, path,
            frame_stack=None, pipeline=None,
        ):  # fmt: skip
            super().__init__(0)
            self.frame_stack = frame_stack
            self.pipeline = pipeline
            self.env_id = env_id
            self.env_kwargs = dict(env_kwargs)
            self.eval_freq = int(eval_freq)
            self.seeds = list(range(int(eval_seed), int(eval_seed) + int(n_units)))
            self.path = path
            self.rows: list[dict] = []
            self._next = self.eval_freq
            self._runner = None

        def _evaluate(self):
            import numpy as np
            from stable_baselines3.common.vec_env import VecNormalize

            from simulator.io import write_dataframe_csv

            from .evaluation.runner import SB3Policy, UnitRunner
            from .evaluation.stats import iqm

            if self._runner is None:
                self._runner = UnitRunner(self.env_id, self.env_kwargs)
            vn = self.model.get_vec_normalize_env()
            vn = vn if isinstance(vn, VecNormalize) else None
            pol = SB3Policy(self.model, vn, frame_stack=self.frame_stack, pipeline=self.pipeline)
            df, _ = self._runner.run(self.seeds, pol)
            e = df["energy_kwh"].to_numpy()
            self.rows.append(
                {
                    "timesteps": int(self.num_timesteps),
                    "energy_kwh_mean": float(np.mean(e)),
                    "energy_kwh_iqm": iqm(e),
                    "return_kwh_mean": float(df["return_kwh"].mean()),
                    "failure_rate": float(df["failed"].mean()),
                    "life_h_mean": float(df["life_h"].mean()),
                    "n_units": len(self.seeds),
                }
            )
            import pandas as pd

            write_dataframe_csv(self.path, pd.DataFrame(self.rows, columns=EVALUATION_COLUMNS))

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:
                self._evaluate()
                while self._next <= self.num_timesteps:
                    self._next += self.eval_freq
            return True

        def _on_training_end(self) -> None:
            if not self.rows or self.rows[-1]["timesteps"] != self.num_timesteps:
                self._evaluate()
            if self._runner is not None:
                self._runner.close()
                self._runner = None

    PeriodicEvalCallback.__module__ = __name__
    PeriodicEvalCallback.__qualname__ = "PeriodicEvalCallback"
    return PeriodicEvalCallback


def __getattr__(name):
    # ``EpisodeStatsCallback`` is built on first access (PEP 562), so that importing this
    # module, and building the CLI parser, does not import torch
    if name == "EpisodeStatsCallback":
        return _episode_stats_callback_class()
    if name == "PeriodicEvalCallback":
        return _periodic_eval_callback_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------- train
def _algo_class(algo):
    algo = VARIANTS.get(algo, algo)
    if algo == "recurrentppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    import stable_baselines3 as sb3

    return getattr(sb3, algo.upper())


def _atomic_save(save, path):
    """Call ``save(tmp)`` on a temporary name in the same folder, then rename to ``path``."""
    path = os.fspath(path)
    root, ext = os.path.splitext(path)
    tmp = f"{os.path.dirname(path)}/.tmp-{os.getpid()}-{os.path.basename(root)}{ext}"
    try:
        save(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _versions() -> dict:
    import gymnasium
    import stable_baselines3
    import torch

    import simulator

    return {
        "bigend": str(simulator.__version__),
        "gymnasium": str(gymnasium.__version__),
        "stable_baselines3": str(stable_baselines3.__version__),
        "torch": str(torch.__version__),
    }


def train(
    algo: str = "ppo",
    env_id: str | None = None,
    hyperparams_path=None,
    n_timesteps: int | None = None,
    seed: int = 0,
    out_dir="runs/ppo",
    env_kwargs_override: Mapping | None = None,
    *,
    progress: bool = False,
    verbose: int = 0,
    device: str = "cpu",
    eval_freq: int | None = None,
    eval_units: int = 20,
    eval_seed: int = EVAL_SEED_START,
) -> Path:
    """Train ``algo`` on ``env_id`` with rl-zoo3 hyperparameters; save the run.

    Parameters
    ----------
    algo : str
        One of :data:`ALGOS` or a variant of :data:`VARIANTS` (trained with its base
        algorithm, recorded under its own name).
    env_id : str, optional
        Gymnasium id (default ``bigend/BearingWear-v1``); also the key of the YAML block.
        The block may name rl-zoo3's ``env_wrapper`` (one of :data:`ENV_WRAPPERS`) and
        ``frame_stack`` (``VecFrameStack`` over the normalised observations).
    hyperparams_path : str or path-like, optional
        rl-zoo3 YAML file (default ``agents/hyperparams/<algo>.yml``).
    n_timesteps : int, optional
        Overrides the file's ``n_timesteps`` (on-policy algorithms round up to whole
        rollouts of ``n_steps * n_envs``).
    seed : int
        Seed of the model and of the sub-envs' first resets (``seed + i``).
    out_dir : str or path-like
        Run folder (created).
    env_kwargs_override : mapping, optional
        Merged over the file's ``env_kwargs`` (e.g. ``{"surrogate_grid": "coarse"}``).
    progress : bool
        tqdm bar over the timesteps.
    verbose : int
        SB3 verbosity.
    device : str
        torch device of the model.
    eval_freq : int, optional
        Every this many timesteps (and at the end), evaluate the deterministic policy on
        ``eval_units`` fixed validation units (reset seeds from ``eval_seed``) and write
        ``evaluations.csv`` (:data:`EVALUATION_COLUMNS`): the learning curve. Default:
        no periodic evaluation.
    eval_units : int
        Validation units of the periodic evaluation, >= 1.
    eval_seed : int
        First validation seed (default :data:`EVAL_SEED_START`).

    Returns
    -------
    pathlib.Path
        ``out_dir``, holding ``model.zip``, ``vecnormalize.pkl``, ``episodes.csv`` and
        ``config.yml`` (and ``evaluations.csv`` with ``eval_freq``).
    """
    import pandas as pd
    import yaml
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

    import envs  # noqa: F401  (registers the ids)
    from envs import ENV_ID
    from simulator._validation import check_choice
    from simulator.io import atomic_write_text, write_dataframe_csv

    check_choice("algo", algo, ALGOS + tuple(VARIANTS))
    env_id = env_id or ENV_ID
    seed = _check_int("seed", seed, 0, 2**31 - 1)
    hp = load_hyperparams(algo, env_id, hyperparams_path)
    if n_timesteps is not None:
        hp["n_timesteps"] = _check_int("n_timesteps", n_timesteps, 1, 10**10)
    total = _check_int("n_timesteps", hp.get("n_timesteps", 0), 1, 10**10)
    n_envs = _check_int("n_envs", hp.get("n_envs", 1), 1, 1024)
    policy = hp.get("policy", "MlpPolicy")
    env_kwargs = dict(hp.get("env_kwargs") or {})
    if env_kwargs_override:
        env_kwargs.update(dict(env_kwargs_override))
    norm_kw = _normalize_kwargs(hp.get("normalize", False))
    wrappers = _env_wrappers(hp.get("env_wrapper"))
    frame_stack = hp.get("frame_stack")
    if frame_stack is not None:
        frame_stack = _check_int("frame_stack", frame_stack, 1, 64)
    from .commit import commit_units
    from .policies import BatchPipeline

    if eval_freq is not None:
        eval_freq = _check_int("eval_freq", eval_freq, 1, 10**10)
        eval_units = _check_int("eval_units", eval_units, 1, 100_000)
        eval_seed = _check_int("eval_seed", eval_seed, 0, 2**31 - 1)
    algo_kw = {k: v for k, v in hp.items() if k not in _ZOO_KEYS}
    if "policy_kwargs" in algo_kw:
        algo_kw["policy_kwargs"] = _policy_kwargs(algo_kw["policy_kwargs"])
    for k in ("learning_rate", "clip_range", "clip_range_vf"):
        if k in algo_kw:
            algo_kw[k] = _schedule(k, algo_kw[k])

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pipe = BatchPipeline(wrappers)
    commit_vec = _commit_vectorized(env_id, env_kwargs, pipe, frame_stack)
    if commit_vec:
        from .commit import CommitVecEnv

        venv = CommitVecEnv(env_id, env_kwargs, n_envs, pipe, seed)
    else:
        venv = make_vec_env(
            env_id,
            n_envs=n_envs,
            seed=seed,
            env_kwargs=env_kwargs,
            monitor_dir=str(out / "monitor"),
            monitor_kwargs={"info_keywords": INFO_KEYWORDS},
            wrapper_class=_wrapper_class(wrappers),
        )
    vn_env = None
    if norm_kw is not None:
        venv = vn_env = VecNormalize(venv, **norm_kw)
    if frame_stack is not None:
        # after VecNormalize, as rl-zoo3 stacks: each frame normalised on its own
        venv = VecFrameStack(venv, frame_stack)
    cls = _algo_class(algo)
    try:
        model = cls(policy, venv, seed=seed, verbose=verbose, device=device, **algo_kw)
    except TypeError as exc:
        venv.close()
        raise ValueError(f"hyperparameters of {algo} for {env_id}: {exc}") from None
    # SB3's default logger makes an empty tempdir/SB3-<time> folder per run; this one
    # writes nowhere but stdout (at verbose >= 1) and keeps the run in its own folder
    from stable_baselines3.common.logger import configure

    model.set_logger(configure(str(out), ["stdout"] if verbose else []))
    cb = _episode_stats_callback_class()(progress=progress)
    callbacks = [cb]
    if eval_freq is not None:
        callbacks.append(
            _periodic_eval_callback_class()(
                env_id,
                env_kwargs,
                eval_freq,
                eval_units,
                eval_seed,
                out / EVALUATIONS_FILE,
                frame_stack=frame_stack,
                pipeline=BatchPipeline(wrappers),
            )
        )
    try:
        model.learn(total_timesteps=total, callback=callbacks)
        _atomic_save(model.save, out / MODEL_FILE)
        if vn_env is not None:
            _atomic_save(vn_env.save, out / VECNORM_FILE)
        cols = [
            "timesteps",
            "env",
            "return_kwh",
            "length",
            "energy_kwh",
            "failure",
            "failed",
            "life_h",
            "clearance_um",
        ]
        write_dataframe_csv(out / EPISODES_FILE, pd.DataFrame(cb.episodes, columns=cols))
        eps = cb.episodes
        config = {
            "algo": algo,
            "algo_class": VARIANTS.get(algo, algo),
            "env_id": env_id,
            "seed": seed,
            "n_timesteps": total,
            "trained_timesteps": int(model.num_timesteps),
            "n_envs": n_envs,
            "policy": policy,
            "normalize": norm_kw,
            "env_wrapper": [{p: kw} for p, kw in wrappers],
            "frame_stack": frame_stack,
            "training_env": (
                {"kind": "commit_vector", "first_unit_seed": commit_units(seed, 0, 1)[0]}
                if commit_vec
                else {"kind": "make_vec_env", "first_reset_seed": seed}
            ),
            "env_kwargs": env_kwargs,
            "hyperparams": {k: v for k, v in hp.items() if k not in ("env_kwargs",)},
            "hyperparams_path": str(hyperparams_path) if hyperparams_path else None,
            "info_keywords": list(INFO_KEYWORDS),
            "files": {
                "model": MODEL_FILE,
                "vecnormalize": VECNORM_FILE if norm_kw is not None else None,
                "episodes": EPISODES_FILE,
                "evaluations": EVALUATIONS_FILE if eval_freq is not None else None,
            },
            "periodic_evaluation": (
                {"eval_freq": eval_freq, "eval_units": eval_units, "eval_seed": eval_seed}
                if eval_freq is not None
                else None
            ),
            "training": {
                "episodes": len(eps),
                "failure_rate": (sum(e["failed"] for e in eps) / len(eps)) if eps else None,
                "mean_energy_kwh": (sum(e["energy_kwh"] for e in eps) / len(eps)) if eps else None,
            },
            "versions": _versions(),
        }
        atomic_write_text(out / CONFIG_FILE, yaml.safe_dump(_plain(config), sort_keys=False))
    finally:
        venv.close()
    return out


def _commit_vectorized(env_id, env_kwargs, pipeline, frame_stack) -> bool:
    """Whether a run trains on :class:`agents.commit.CommitVecEnv`: a
    :class:`agents.policies.ProbeThenCommit` run of an id with a vector entry point at
    surrogate fidelity (otherwise the wrapped single envs of ``make_vec_env``)."""
    import gymnasium as gym

    if not any(p == "agents.policies.ProbeThenCommit" for p, _ in pipeline.wrappers):
        return False
    if frame_stack is not None:
        raise ValueError("a ProbeThenCommit run makes one decision per unit: no frame_stack")
    spec = gym.registry[env_id]
    return spec.vector_entry_point is not None and (
        dict(env_kwargs).get("fidelity", "surrogate") == "surrogate"
    )


def _plain(obj):
    """YAML-safe copy (tuples to lists, numpy scalars to Python)."""
    from simulator.io import to_jsonable

    return to_jsonable(obj)


# ---------------------------------------------------------------------- evaluate
def _read_config(model_dir) -> dict:
    import yaml

    p = Path(model_dir) / CONFIG_FILE
    if not p.is_file():
        raise ValueError(f"model_dir={str(model_dir)!r} holds no {CONFIG_FILE} (not a run folder)")
    with open(p) as fh:
        return yaml.safe_load(fh)


class AgentPolicy:
    """A trained SB3 model as a ``policy(obs, info) -> action`` of the raw env.

    The run's observation pipeline is applied as in training (VecNormalize statistics,
    frozen; ``frame_stack`` frames, zeros before the first), and a set-point-grid agent's
    index is mapped to its normalised continuous action, so the policy acts in the
    unwrapped env. One unit at a time: :class:`agents.evaluation.runner.SB3Policy`
    (:meth:`batched`) is the same on a batch.

    Attributes
    ----------
    model : stable_baselines3 BaseAlgorithm
    vecnormalize : VecNormalize or None
        Reloaded statistics, frozen (``training=False``, ``norm_reward=False``).
    frame_stack : int or None
        Stacked observations of the run.
    action_table : numpy.ndarray or None
        ``(n, 2)`` normalised set-points of a discrete set-point-grid run (the
        ``pipeline``'s, when one is given).
    """

    def __init__(
        self, model, vecnormalize=None, deterministic=True, name=None, *,
        frame_stack=None, action_table=None, pipeline=None, env=None,
    ):  # fmt: skip

        self.pipeline = pipeline
        self._env = env
        self.model = model
        self.vecnormalize = vecnormalize
        self.deterministic = deterministic
        self.name = name or type(model).__name__.lower()
        self.frame_stack = frame_stack
        self.action_table = action_table if pipeline is None else pipeline.action_table
        self._pol = self.batched()
        self._pol.start(env, [0])

    def batched(self, name=None):
        """The same agent as a batched policy (:class:`agents.evaluation.runner.SB3Policy`)."""
        from .evaluation.runner import SB3Policy

        return SB3Policy(
            self.model,
            self.vecnormalize,
            deterministic=self.deterministic,
            name=name or self.name,
            frame_stack=self.frame_stack,
            action_table=self.action_table,
            pipeline=self.pipeline,
        )

    def reset(self) -> None:
        """Forget the recurrent state and the frame stack; call at each reset."""
        self._pol.start(self._env, [0])

    def __call__(self, obs, info=None):
        import numpy as np

        from .evaluation.runner import _batch_info

        binfo = None if info is None else _batch_info(info)
        return self._pol.act(np.asarray(obs, dtype=np.float32)[None], binfo)[0]


def load_agent(model_dir, env=None):
    """Reload a run of :func:`train`: ``(AgentPolicy, env, config)``.

    ``env`` (a single env of the run's id and kwargs, unwrapped by the run's
    ``env_wrapper``: the policy maps its actions) is made if not given; the saved
    VecNormalize statistics are loaded onto it, frozen.
    """
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import envs  # noqa: F401

    cfg = _read_config(model_dir)
    d = Path(model_dir)
    if env is None:
        env = gym.make(cfg["env_id"], **(cfg.get("env_kwargs") or {}))
    model = _algo_class(cfg["algo"]).load(d / MODEL_FILE, device="cpu")
    from .policies import BatchPipeline

    wrappers = []
    for item in cfg.get("env_wrapper") or []:
        wrappers.extend(_env_wrappers(item))
    vn = None
    if (cfg.get("files") or {}).get("vecnormalize"):
        # the statistics are of the wrapped observation (the spaces only are read)
        wrap = _wrapper_class(wrappers)
        spaces_env = env if wrap is None else wrap(env)
        vn = VecNormalize.load(str(d / VECNORM_FILE), DummyVecEnv([lambda: spaces_env]))
        vn.training = False
        vn.norm_reward = False
    pol = AgentPolicy(
        model,
        vn,
        name=cfg["algo"],
        frame_stack=cfg.get("frame_stack"),
        pipeline=BatchPipeline(wrappers),
        env=env,
    )
    return pol, env, cfg


def _episode_stats(dfs) -> dict:
    import numpy as np

    ret = np.array([df["reward"].sum() for df in dfs])
    energy = np.array([df["energy_kwh"].sum() for df in dfs])
    failed = np.array([bool(df["terminated"].iloc[-1]) for df in dfs])
    life = np.array([df["operating_hours"].iloc[-1] for df in dfs])
    return {
        "mean_return_kwh": float(ret.mean()),
        "std_return_kwh": float(ret.std()),
        "mean_energy_kwh": float(energy.mean()),
        "failure_rate": float(failed.mean()),
        "mean_life_h": float(life.mean()),
        "returns_kwh": [float(v) for v in ret],
        "life_h": [float(v) for v in life],
        "failures": [str(df["failure"].iloc[-1]) for df in dfs],
    }


DEFAULT_BASELINES = ("gentle", "harsh", "threshold", "random")


def evaluate(
    model_dir,
    n_episodes: int = 10,
    seed: int = 1000,
    *,
    baselines=DEFAULT_BASELINES,
    json_path=None,
    progress: bool = False,
) -> dict:
    """Evaluate a trained run against the baselines on the same units.

    Episode ``k`` of every policy resets with seed ``seed + k`` (the same unit), in an
    env of the run's id and ``env_kwargs`` (so its ``TimeLimit``). The agent acts
    deterministically on observations normalised with the saved, frozen VecNormalize
    statistics; rewards are the env's own [kWh].

    Parameters
    ----------
    model_dir : str or path-like
        A folder written by :func:`train`.
    n_episodes : int
        Episodes per policy, >= 1.
    seed : int
        First reset seed (keep it away from the training seeds).
    baselines : sequence of str
        Names of :data:`agents.policies.POLICIES` to compare with.
    json_path : str or path-like, optional
        Write the result there (atomically).
    progress : bool
        tqdm bar over episodes.

    Returns
    -------
    dict
        ``{"agent": stats, "baselines": {name: stats}, ...}`` where ``stats`` has
        ``mean_return_kwh``, ``mean_energy_kwh``, ``failure_rate``, ``mean_life_h``
        (and per-episode lists).
    """
    import numpy as np

    from simulator._validation import check_choice

    from .policies import POLICIES, make_policy
    from .rollout import rollout_episode

    n_episodes = _check_int("n_episodes", n_episodes, 1, 10**6)
    seed = _check_int("seed", seed, 0, 2**31 - 1)
    for b in baselines:
        check_choice("baselines", b, POLICIES)
    agent, env, cfg = load_agent(model_dir)
    try:
        pols = {"agent": agent}
        for b in baselines:
            kw = {"rng": np.random.default_rng([seed, 1])} if b == "random" else {}
            pols[b] = make_policy(b, env, **kw)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n_episodes * len(pols), desc="evaluate", unit="episode")
        res = {}
        for name, pol in pols.items():
            dfs = []
            for k in range(n_episodes):
                dfs.append(rollout_episode(env, pol, seed=seed + k))
                if bar is not None:
                    bar.update(1)
            res[name] = _episode_stats(dfs)
        if bar is not None:
            bar.close()
    finally:
        env.close()
    out = {
        "model_dir": str(model_dir),
        "algo": cfg["algo"],
        "env_id": cfg["env_id"],
        "env_kwargs": cfg.get("env_kwargs"),
        "n_episodes": n_episodes,
        "seeds": [seed, seed + n_episodes - 1],
        "agent": res.pop("agent"),
        "baselines": res,
    }
    if json_path is not None:
        from simulator.io import write_json

        write_json(json_path, out)
    return out


# ---------------------------------------------------------------------- CLI
def add_train_parser(subparsers):
    """Add the ``train`` subcommand to ``subparsers`` (of :func:`agents.cli.build_parser`)."""
    from envs import ENV_ID
    from envs.surrogate import GRIDS
    from simulator._cli_common import _range

    p = subparsers.add_parser(
        "train", help="train an SB3 agent (rl-zoo3 hyperparameters) and compare to baselines"
    )
    p.add_argument("--algo", choices=ALGOS + tuple(VARIANTS), default="ppo")
    p.add_argument("--env-id", default=ENV_ID)
    p.add_argument(
        "--hyperparams",
        default=None,
        help="rl-zoo3 YAML file (default: agents/hyperparams/<algo>.yml)",
    )
    p.add_argument(
        "--n-timesteps",
        type=_range("--n-timesteps", 1, 10**10, integer=True),
        default=None,
        help="overrides the file's n_timesteps",
    )
    p.add_argument("--seed", type=_range("--seed", 0, 2**31 - 1, integer=True), default=0)
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument(
        "--surrogate-grid",
        choices=sorted(GRIDS),
        default=None,
        help="overrides env_kwargs.surrogate_grid",
    )
    p.add_argument(
        "--eval-episodes",
        type=_range("--eval-episodes", 0, 10**6, integer=True),
        default=5,
        help="episodes per policy in the evaluation (0: none)",
    )
    p.add_argument(
        "--eval-seed", type=_range("--eval-seed", 0, 2**31 - 1, integer=True), default=1000
    )
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_train)
    return p


def cmd_train(args) -> int:
    """``bigend train``: :func:`train`, then :func:`evaluate` into ``<out>/evaluation.json``."""
    from simulator._cli_common import prepare_outputs

    prepare_outputs(dirs={"--out": args.out})
    override = {}
    if getattr(args, "surrogate_grid", None):
        override["surrogate_grid"] = args.surrogate_grid
    progress = not getattr(args, "no_progress", False)
    out = train(
        algo=args.algo,
        env_id=args.env_id,
        hyperparams_path=args.hyperparams,
        n_timesteps=args.n_timesteps,
        seed=args.seed,
        out_dir=args.out,
        env_kwargs_override=override or None,
        progress=progress,
    )
    n_eval = getattr(args, "eval_episodes", 5)
    if n_eval:
        res = evaluate(
            out,
            n_episodes=n_eval,
            seed=getattr(args, "eval_seed", 1000),
            json_path=out / "evaluation.json",
            progress=progress,
        )
        table = {"agent": res["agent"], **res["baselines"]}
        keys = ("mean_return_kwh", "mean_energy_kwh", "failure_rate", "mean_life_h")
        print(
            json.dumps({n: {k: round(s[k], 3) for k in keys} for n, s in table.items()}, indent=2)
        )
        print(f"wrote {out}/{MODEL_FILE}, {VECNORM_FILE}, {CONFIG_FILE}, evaluation.json")
    else:
        print(f"wrote {out}/{MODEL_FILE}, {VECNORM_FILE}, {CONFIG_FILE}")
    return 0
