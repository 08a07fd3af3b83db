"""A learning signal: PPO beats the random policy on fixed held-out units.

PPO with the packaged hyperparameters (``agents/hyperparams/ppo.yml``), 8192 timesteps
(two rollouts of 8 envs x 512 steps) on the coarse surrogate with 200-step episodes,
evaluated with deterministic actions on 40 fixed units (reset seeds 900000-900039,
disjoint from the training envs' seeds 0-7) against the uniform random policy on the
same units. The margin is judged by the noise: the stratified bootstrap 95 % CI of the
IQM return difference (units paired) must exclude 0. Measured for training seeds 0, 1, 2:
differences of about +1000 to +1200 kWh with CIs of [+480, +1370] or tighter.

What this does and does not show: at this budget the deterministic policy stays close to
its initial mean action (the mid set-point, 2250 rpm / 80 N m), whose return on these
units (1380 kWh) is also above random's (864 kWh); the test guards the training and
evaluation plumbing end to end (normalisation, deterministic actions, reload), not that
PPO beats the best constant set-point (that is the results' job, experiments/rl_results.py).
"""

import numpy as np
import pytest

from agents.evaluation.baselines import UniformRandom
from agents.evaluation.runner import SB3Policy, UnitRunner
from agents.evaluation.stats import iqm_difference_ci
from agents.train import load_agent, train
from tests.agents.conftest import COARSE

from .conftest import ENV_V0

KW = {**COARSE, "max_episode_steps": 200}
UNITS = list(range(900_000, 900_040))


@pytest.fixture(scope="module")
def eval_runner(coarse_env):
    r = UnitRunner(ENV_V0, KW)
    yield r
    r.close()


def _margin(runner, run_dir, seed):
    agent, _, _ = load_agent(run_dir, env=runner.single_env())
    ppo, _ = runner.run(UNITS, SB3Policy(agent.model, agent.vecnormalize))
    rnd, _ = runner.run(UNITS, UniformRandom(0))
    return iqm_difference_ci(
        ppo["return_kwh"].to_numpy(),
        rnd["return_kwh"].to_numpy(),
        rng=np.random.default_rng(seed),
        n_boot=2000,
    )


def test_ppo_beats_random_on_held_out_units(eval_runner, tmp_path):
    d = train(
        "ppo", env_id=ENV_V0, n_timesteps=8192, seed=0, out_dir=tmp_path, env_kwargs_override=KW
    )
    diff, (lo, hi) = _margin(eval_runner, d, 0)
    assert lo > 0.0, f"IQM return gain over random {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_ppo_beats_random_other_seeds(eval_runner, tmp_path, seed):
    """The same for training seeds 1 and 2 (robustness across seeds)."""
    d = train(
        "ppo", env_id=ENV_V0, n_timesteps=8192, seed=seed, out_dir=tmp_path, env_kwargs_override=KW
    )
    diff, (lo, hi) = _margin(eval_runner, d, seed)
    assert lo > 0.0, f"IQM return gain over random {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"
