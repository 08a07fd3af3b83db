"""Shared fixtures of the agents tests.

The surrogate table is built by the full simulator on first use and cached in
``BIGEND_CACHE_DIR``; the agents tests use the coarse grid, built once per session in a
temporary folder. When the top-level ``tests/conftest.py`` has already pointed the cache
at a session temporary folder, that folder is reused (building the table twice would
cost 10-20 s on a 2-core machine).
"""

import os
from pathlib import Path

import pytest

#: env kwargs of every agents test: the coarse response table (~10 s to build once).
COARSE = {"surrogate_grid": "coarse"}

#: A nominal unit (mid-range draws, Table I's 100 um clearance): under the surrogate its
#: wear, and so its life, does not depend on the reset seed, which only varies the
#: structure and the feature noise.
NOMINAL_UNIT = {
    "clearance_um": 100.0,
    "viscosity_pas": 0.0115,
    "roughness_um": 0.35,
    "wear_multiplier": 1.0,
}


@pytest.fixture(scope="session", autouse=True)
def agents_cache_dir(tmp_path_factory):
    """``BIGEND_CACHE_DIR`` in a session temporary folder (set via ``os.environ``)."""
    base = tmp_path_factory.getbasetemp().resolve()
    cur = os.environ.get("BIGEND_CACHE_DIR")
    if cur and Path(cur).resolve().is_relative_to(base):
        yield Path(cur)
        return
    d = tmp_path_factory.mktemp("bigend_cache_agents")
    os.environ["BIGEND_CACHE_DIR"] = str(d)
    try:
        yield d
    finally:
        if cur is None:
            os.environ.pop("BIGEND_CACHE_DIR", None)
        else:
            os.environ["BIGEND_CACHE_DIR"] = cur


@pytest.fixture(scope="session")
def coarse_env(agents_cache_dir):
    """A ``gym.make`` of the registered id on the coarse table (built here, once)."""
    import gymnasium as gym

    import envs  # noqa: F401

    env = gym.make("bigend/BearingWear-v1", **COARSE)
    _ = env.unwrapped.table
    yield env
    env.close()


@pytest.fixture(scope="session")
def trained_run(coarse_env, tmp_path_factory):
    """A PPO run of the packaged hyperparameters for 2048 timesteps (one rollout of
    8 envs x 512 steps, so 4096 are taken), episodes cut at 200 steps so that every
    sub-env finishes several and evaluation stays short."""
    from agents.train import train

    out = tmp_path_factory.mktemp("ppo_run")
    return train(
        "ppo",
        n_timesteps=2048,
        seed=0,
        out_dir=out,
        env_kwargs_override={**COARSE, "max_episode_steps": 200},
    )
