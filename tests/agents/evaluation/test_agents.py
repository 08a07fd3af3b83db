"""The agents' hyperparameter files (rl-zoo3 form): each trains a few hundred steps on
the coarse surrogate and reloads to the same deterministic actions; rl-zoo3 itself runs
the env from ``--gym-packages envs`` when it is installed."""

import os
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
    # SB3's default logger folder (tempdir/SB3-<time>) goes to the test's folder instead
    env = {**os.environ, "SB3_LOGDIR": str(tmp_path / "sb3")}
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
    assert p.returncode == 0, p.stderr[-2000:]


def test_setpoint_grid_actions_are_the_protocols_grid(coarse_env):
    """``SetpointGridActions`` index ``k`` is the ``k``-th set-point of the protocol's
    ``SetpointGrid`` (speed-major), by the definition of the env's linear action map
    (``EnvPhysics.action_to_setpoint``): the 5 x 5 grid holds 1875 rpm / 80 N m, the best
    constant of ``experiments/results/v1/decision_problem.md``. Exact up to float32
    rounding of the normalised action (relative 1e-6 of the 1500 rpm span)."""
    import gymnasium as gym

    from agents.evaluation.baselines import SetpointGrid
    from agents.policies import SetpointGridActions

    env = SetpointGridActions(gym.make(ENV_V1, **COARSE))
    ph = env.unwrapped.physics
    pts = SetpointGrid(5, 5).points(ph)
    assert env.action_space.n == 25
    for k, (s, ld) in enumerate(pts):
        got = ph.action_to_setpoint(env.action(k))
        np.testing.assert_allclose(np.ravel(got), [s, ld], rtol=1e-6)
    assert (1875.0, 80.0) in pts
    with pytest.raises(ValueError, match=r"action=25 is outside"):
        env.action(25)
    with pytest.raises(ValueError, match="action_type='continuous'"):
        SetpointGridActions(gym.make(ENV_V1, action_type="discrete", **COARSE))
    env.close()


def test_frame_stack_and_grid_agent_evaluates_as_trained(coarse_env, tmp_path):
    """A PPO run with rl-zoo3's ``env_wrapper`` (the set-point grid) and ``frame_stack``:
    the evaluation's batched policy (normalise, stack, map the index) gives the same
    actions as the training pipeline itself, ``VecFrameStack(VecNormalize(DummyVecEnv(
    SetpointGridActions(env))))`` with the saved statistics, on the same unit, step by
    step (a definition: the same network on the same stacked inputs, so exact); and the
    single-env ``AgentPolicy`` equals the vector runner per unit."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize

    from agents.policies import SetpointGridActions

    hp = load_hyperparams("ppo")
    hp.update(
        n_steps=64,
        batch_size=64,
        n_envs=2,
        frame_stack=3,
        env_wrapper=[{"agents.policies.SetpointGridActions": {"n_speed": 5, "n_load": 5}}],
    )
    d, kw = _train_small("ppo", hp, tmp_path)
    agent, env, cfg = load_agent(d)
    assert cfg["frame_stack"] == 3 and agent.action_table.shape == (25, 2)
    # the training pipeline, rebuilt around the saved statistics
    venv = DummyVecEnv([lambda: SetpointGridActions(gym.make(ENV_V1, **kw))])
    venv = VecNormalize.load(str(d / "vecnormalize.pkl"), venv)
    venv.training = False
    stacked = VecFrameStack(venv, 3)
    pol = _steps_as_trained(agent, env, stacked, lambda a: agent.action_table[int(a[0])])
    vec, one = _vector_and_single(pol, agent, kw)
    assert vec.equals(one)


def _train_small(variant, hp, tmp_path):
    """``variant`` trained 128 steps from the hyperparameters ``hp`` (written as an rl-zoo3
    file keyed by v1) on the coarse table with 30-step episodes; returns (run dir, the
    env kwargs)."""
    import yaml

    path = tmp_path / "hp.yml"
    path.write_text(yaml.safe_dump({ENV_V1: hp}))
    kw = {**COARSE, "max_episode_steps": 30}
    d = train(variant, env_id=ENV_V1, hyperparams_path=path, n_timesteps=128, seed=0,
              out_dir=tmp_path / "run", env_kwargs_override=kw)  # fmt: skip
    return d, kw


def _steps_as_trained(agent, env, venv, env_action, seed=4321, steps=12):
    """Step the training pipeline ``venv`` (the saved statistics, frozen) and the raw
    ``env`` under the evaluation's batched policy side by side from the same unit: the
    policy must hand the env ``env_action(model action)``, the action the training
    wrappers give it. Closes both; returns the batched policy."""
    venv.seed(seed)
    obs = venv.reset()
    pol = agent.batched()
    raw, info = env.reset(seed=seed)
    pol.start(env, [seed])
    for _ in range(steps):
        a_model, _ = agent.model.predict(obs, deterministic=True)
        a_eval = pol.act(np.asarray(raw)[None], {"operating_hours": [info["operating_hours"]]})
        np.testing.assert_array_equal(a_eval[0], env_action(a_model))
        obs, _, done, _ = venv.step(a_model)
        raw, _, term, trunc, info = env.step(a_eval[0])
        assert bool(done[0]) == (term or trunc)
        if done[0]:
            break
    venv.close()
    env.close()
    return pol


def _vector_and_single(pol, agent, kw, units=range(800, 803)):
    """The batched policy in the vector runner and the agent unit by unit: (vec, one)."""
    r = UnitRunner(ENV_V1, kw)
    try:
        vec, _ = r.run(units, pol)
        single = UnitRunner(ENV_V1, kw, vectorized=False)
        one, _ = single.run(units, agent.batched())
        single.close()
    finally:
        r.close()
    return vec, one


def test_residual_variant_train_and_eval_pipelines_agree(coarse_env, tmp_path):
    """``ppo_residual`` (residual set-points around the best constant, the mission clock
    appended): the evaluation's batch maps (:class:`agents.policies.BatchPipeline`) give
    the env exactly the actions the training wrappers give it, step for step, with the
    clock read from ``info["operating_hours"]``; the single-env ``AgentPolicy`` equals
    the vector runner per unit."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.policies import ResidualSetpointActions, ServiceHoursObservation

    hp = load_hyperparams("ppo_residual")
    assert [next(iter(w)) if isinstance(w, dict) else w for w in hp["env_wrapper"]] == [
        "agents.policies.ResidualSetpointActions",
        "agents.policies.ServiceHoursObservation",
    ]
    hp.update(n_steps=64, batch_size=64, n_envs=2)
    d, kw = _train_small("ppo_residual", hp, tmp_path)
    agent, env, cfg = load_agent(d)

    def wrapped():
        return ServiceHoursObservation(
            ResidualSetpointActions(gym.make(ENV_V1, **kw), 1875.0, 80.0, 0.5)
        )

    w = wrapped()
    # the clock: 30 steps x 25 h is the mission of this env
    assert w.horizon_h == 30 * 25.0 and w.observation_space.shape == (29,)
    venv = VecNormalize.load(str(d / "vecnormalize.pkl"), DummyVecEnv([wrapped]))
    venv.training = False
    # what the training wrapper (the residual map) hands the env for the model's action
    pol = _steps_as_trained(agent, env, venv, lambda a: w.env.action(a[0]))
    vec, one = _vector_and_single(pol, agent, kw)
    # the model's float32 matrix products sum in a batch-size-dependent order (a batch of
    # 3 against 3 of 1), so continuous actions differ by a few ulp: the same steps and
    # failures, energies equal to float32 rounding (rtol 1e-5, 100 float32 eps)
    np.testing.assert_array_equal(vec["steps"], one["steps"])
    np.testing.assert_array_equal(vec["failed"], one["failed"])
    np.testing.assert_allclose(vec["energy_kwh"], one["energy_kwh"], rtol=1e-5)


def test_residual_actions_start_at_the_base_set_point(coarse_env):
    """Residual policy learning's starting point: a zero residual is the base set-point
    (1875 rpm / 80 N m maps to (-0.5, 0) in the 1500-3000 rpm, 50-110 N m ranges: the
    linear map of the action space), the residual's reach is ``scale``, and the env
    action is clipped into [-1, 1]."""
    import gymnasium as gym

    from agents.policies import ResidualSetpointActions

    env = ResidualSetpointActions(gym.make(ENV_V1, **COARSE), 1875.0, 80.0, 0.5)
    np.testing.assert_array_equal(env.action(np.zeros(2, np.float32)), [-0.5, 0.0])
    np.testing.assert_array_equal(env.action(np.array([1.0, -1.0], np.float32)), [0.0, -0.5])
    np.testing.assert_array_equal(env.action(np.array([-1.0, 1.0], np.float32)), [-1.0, 0.5])
    env.close()
    with pytest.raises(ValueError, match="scale"):
        ResidualSetpointActions(gym.make(ENV_V1, **COARSE), 1875.0, 80.0, 3.0)
    with pytest.raises(ValueError, match="speed_rpm"):
        ResidualSetpointActions(gym.make(ENV_V1, **COARSE), 4000.0, 80.0)
