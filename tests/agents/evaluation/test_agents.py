"""The agents' hyperparameter files (rl-zoo3 form): each trains a few hundred steps on
the coarse surrogate and reloads to the same deterministic actions; rl-zoo3 itself runs
the env from ``--gym-packages envs`` when it is installed."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.evaluation.runner import SB3Policy, UnitRunner
from agents.train import ALGOS, EVALUATIONS_FILE, load_agent, load_hyperparams, train
from tests.agents.conftest import COARSE

from .conftest import ENV_V0, ENV_V1

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("algo", ["ppo", "sac", "a2c", "recurrentppo"])
def test_hyperparams_keyed_by_v1_and_v0(algo):
    """Each file has a block of its own for each id (rl-zoo3 reads the block of the env it
    trains); the default id is v1 (``envs.ENV_ID``)."""
    import yaml

    import envs

    assert algo in ALGOS and envs.ENV_ID == ENV_V1
    doc = yaml.safe_load((ROOT / "agents" / "hyperparams" / f"{algo}.yml").read_text())
    assert set(doc) == {ENV_V0, ENV_V1}
    assert load_hyperparams(algo) == doc[ENV_V1]


@pytest.mark.parametrize(
    # RecurrentPPO rounds up to one rollout of 8 x 256 steps and trains an LSTM: slow
    "algo",
    ["sac", "a2c", pytest.param("recurrentppo", marks=pytest.mark.slow)],
)
def test_trains_and_reloads(algo, coarse_env, tmp_path):
    """A few hundred steps, the periodic evaluation log written, and the reloaded model
    (with its VecNormalize statistics) acts as the saved one: the same deterministic
    actions and so the same per-unit KPIs on fixed units, twice."""
    kw = {**COARSE, "max_episode_steps": 100}
    d = train(
        algo,
        env_id=ENV_V1,
        n_timesteps=300,
        seed=0,
        out_dir=tmp_path,
        env_kwargs_override=kw,
        eval_freq=150,
        eval_units=4,
    )
    assert (d / EVALUATIONS_FILE).is_file()
    r = UnitRunner(ENV_V1, kw)
    try:
        res = []
        for _ in range(2):
            agent, _, cfg = load_agent(d, env=r.single_env())
            df, _ = r.run(range(700, 704), SB3Policy(agent.model, agent.vecnormalize))
            res.append(df)
        assert cfg["algo"] == algo
        assert res[0].equals(res[1])
        assert np.all(res[0]["steps"] >= 1)
    finally:
        r.close()


def test_rl_zoo3_trains_the_env(tmp_path):
    """``python -m rl_zoo3.train --algo ppo --env bigend/BearingWear-v1 --gym-packages envs
    --conf-file agents/hyperparams/ppo.yml -n 256``: the env and the YAML are usable by
    rl-zoo3 unchanged (needs rl-zoo3==2.9.2 in the test extra)."""
    pytest.importorskip("rl_zoo3", reason="rl-zoo3 is not installed (needs rl-zoo3==2.9.2)")
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        ENV_V1,
        "--gym-packages",
        "envs",
        "--conf-file",
        "agents/hyperparams/ppo.yml",
        "-n",
        "256",
        "--log-folder",
        str(tmp_path),
        "--env-kwargs",
        "surrogate_grid:'coarse'",
    ]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
