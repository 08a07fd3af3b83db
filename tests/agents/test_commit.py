"""Probe, then commit (``ppo_commit``, ``ppo_commit_grid``): the one-decision env and its
batched twin.

The contract checked here is an identity, so the tolerances are exact: the vector env
equals the single env bit for bit (``envs.vector``), hence the batched training env
(:class:`agents.commit.CommitVecEnv`) must give the wrapped single env's
(:class:`agents.policies.ProbeThenCommit`) observations, returns and energies exactly,
and the evaluation's batched agent must hand the env the actions the trained model
gives the wrapper.
"""

import gymnasium as gym
import numpy as np
import pytest

from agents.commit import COMMIT_SEED_START, COMMIT_SEEDS_PER_RUN, CommitVecEnv, commit_units
from agents.evaluation.protocol import HELD_OUT_SEED_START
from agents.evaluation.runner import UnitRunner
from agents.policies import (
    BatchPipeline,
    ProbeThenCommit,
    ResidualSetpointActions,
    SetpointGridActions,
)
from agents.train import load_agent, load_hyperparams, train
from tests.agents.conftest import COARSE

ENV = "bigend/BearingWear-v1"
#: features+ae on the coarse table, 60-step lives (1500 h): whole lives in a test
KW = {**COARSE, "obs_mode": "features+ae", "max_episode_steps": 60}
#: the packaged run's wrappers: probe 4 steps at 1875 rpm / 80 N m, residual of scale 1
BASE = {"speed_rpm": 1875.0, "load_nm": 80.0}
WRAPPERS = [
    ("agents.policies.ProbeThenCommit", {**BASE, "probe_steps": 4}),
    ("agents.policies.ResidualSetpointActions", {**BASE, "scale": 1.0}),
]
#: commit actions spanning the box (the residual reaches every corner from the base)
ACTIONS = np.array([[0.0, 0.0], [1.0, 1.0], [-1.0, -1.0], [0.7, -0.3]], dtype=np.float32)
#: grid commit actions: the corners (1500/50, 3000/110), the best constant (1875/80 is
#: row 1 * 5 + 2) and an inner point
GRID_ACTIONS = np.array([0, 24, 7, 13], dtype=np.int64)


def _wrapped(**kw):
    env = gym.make(ENV, **{**KW, **kw})
    return ResidualSetpointActions(ProbeThenCommit(env, 1875.0, 80.0, 4), 1875.0, 80.0, 1.0)


def _grid_wrappers(**probe):
    """A grid variant's packaged wrappers: the same probe with the options ``probe`` of
    :class:`ProbeThenCommit`, then one of the 5 x 5 grid's set-points."""
    return [
        ("agents.policies.ProbeThenCommit", {**BASE, "probe_steps": 4, **probe}),
        ("agents.policies.SetpointGridActions", {"n_speed": 5, "n_load": 5}),
    ]


def _grid_env(**probe):
    """The single env those wrappers build: ``make(**env_kwargs)``."""

    def make(**kw):
        env = gym.make(ENV, **{**KW, **kw})
        return SetpointGridActions(ProbeThenCommit(env, 1875.0, 80.0, 4, **probe), 5, 5)

    return make


#: ``ppo_commit_grid_noise``'s training-time AE reading error [dB] (bias, sd)
NOISE = {"ae_bias_db": -0.22, "ae_noise_db": 1.28}
#: ``ppo_commit_grid_risk``'s training-time price of a failure [kWh], on top of the noise
PRICE = {"failure_price_kwh": 80000.0}
#: ``ppo_commit_binned``'s AE bin edges [dB]: the AE rule's, tuned on the baseline-tuning
#: units of the grid agent's results (checked against that file below)
RULE_FILE = "experiments/results/rl-commit-grid/baselines.json"
BINS = {"ae_bins_db": [1.5851938724517822, 11.834237051010133, 19.9949010848999,
                       29.290357303619388]}  # fmt: skip
GRID_WRAPPERS, _wrapped_grid = _grid_wrappers(), _grid_env()
NOISE_WRAPPERS, _wrapped_grid_noise = _grid_wrappers(**NOISE), _grid_env(**NOISE)
RISK_WRAPPERS, _wrapped_grid_risk = _grid_wrappers(**NOISE, **PRICE), _grid_env(**NOISE, **PRICE)
BINNED_WRAPPERS, _wrapped_binned = _grid_wrappers(**BINS), _grid_env(**BINS)


#: variant -> (its packaged wrappers, the single env they build in training, commit
#: actions, the single env evaluation reads: the clean probe reading)
VARIANTS = {
    "ppo_commit": (WRAPPERS, _wrapped, ACTIONS, _wrapped),
    "ppo_commit_grid": (GRID_WRAPPERS, _wrapped_grid, GRID_ACTIONS, _wrapped_grid),
    "ppo_commit_grid_noise": (NOISE_WRAPPERS, _wrapped_grid_noise, GRID_ACTIONS, _wrapped_grid),
    "ppo_commit_grid_risk": (RISK_WRAPPERS, _wrapped_grid_risk, GRID_ACTIONS, _wrapped_grid),
    "ppo_commit_binned": (BINNED_WRAPPERS, _wrapped_binned, GRID_ACTIONS, _wrapped_binned),
}


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_packaged_hyperparams_use_the_wrappers_tested_here(variant):
    hp = load_hyperparams(variant)
    got = [(next(iter(w)), dict(next(iter(w.values())))) for w in hp["env_wrapper"]]
    assert got == VARIANTS[variant][0]
    assert hp["env_kwargs"]["obs_mode"] == "features+ae"


def test_units_are_disjoint_from_the_protocols_ranges():
    """Training units of seed s start at 2,000,000 + 10^7 s: above the held-out range
    (10^6 + k, k < 10^6 as the CLI allows) and apart from every other seed's block."""
    assert COMMIT_SEED_START >= HELD_OUT_SEED_START + 10**6
    assert commit_units(0, 0, 3) == [COMMIT_SEED_START + k for k in range(3)]
    assert commit_units(2, 5, 1) == [COMMIT_SEED_START + 2 * COMMIT_SEEDS_PER_RUN + 5]
    with pytest.raises(ValueError, match="training units"):
        commit_units(0, COMMIT_SEEDS_PER_RUN - 1, 2)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_commit_vec_env_equals_the_wrapped_single_env(coarse_env, variant):
    """Two batches of 4 units: each observation is the wrapper's probe mean of the same
    unit bit for bit, each reward its whole-life return, ``energy_kwh`` its energy, and
    the second batch holds the next four units (continuous residual and grid actions)."""
    wrappers, make, actions, _ = VARIANTS[variant]
    venv = CommitVecEnv(ENV, KW, 4, BatchPipeline(wrappers), seed=1)
    single = make()
    try:
        assert venv.action_space == single.action_space
        obs = venv.reset()
        for batch in range(2):
            seeds = commit_units(1, 4 * batch, 4)
            venv.step_async(actions)
            nxt, rew, done, infos = venv.step_wait()
            assert done.all() and [i["unit_seed"] for i in infos] == seeds
            for i, s in enumerate(seeds):
                o, _ = single.reset(seed=s)
                np.testing.assert_array_equal(obs[i], o)
                _, r, term, trunc, info = single.step(actions[i])
                assert term and not trunc
                assert rew[i] == np.float32(r)
                assert infos[i]["energy_kwh"] == info["energy_kwh"]
                assert infos[i]["episode"]["r"] == r
            obs = nxt
    finally:
        venv.close()
        single.close()


def test_wrapper_holds_the_probe_then_the_action(coarse_env):
    """The unit runs the probe set-point for exactly ``probe_steps`` steps, then the
    committed set-point to the end of its life (read back from the env's ``info``)."""
    env = gym.make(ENV, **KW)
    seen = []

    class Spy(gym.Wrapper):
        def step(self, a):
            out = super().step(a)
            seen.append((out[4]["speed_rpm"], out[4]["load_nm"]))
            return out

    w = ResidualSetpointActions(ProbeThenCommit(Spy(env), 1875.0, 80.0, 4), 1875.0, 80.0, 1.0)
    w.reset(seed=7)
    _, _, _, _, info = w.step(np.array([1.0, -1.0], np.float32))
    # residual +1 speed from 1875 rpm reaches 2625 rpm; -1 load from 80 N m reaches 50
    assert seen[:4] == [(1875.0, 80.0)] * 4
    assert set(seen[4:]) == {(2625.0, 50.0)}
    assert len(seen) > 4


def test_pipeline_refuses_what_the_batch_cannot_replay():
    with pytest.raises(ValueError, match="first"):
        BatchPipeline(WRAPPERS[::-1])
    with pytest.raises(ValueError, match="observation wrapper"):
        BatchPipeline([*WRAPPERS, ("agents.policies.ServiceHoursObservation", {})])


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_trained_commit_agent_evaluates_as_trained(coarse_env, tmp_path, variant):
    """A tiny run (8 decisions) reloads, and the evaluation's batched agent on the vector
    env gives each unit what the model's action on the wrapper's probe observation gives
    the single env. The model's float32 matrix products sum in a batch-size-dependent
    order, so continuous actions may differ by a few ulp: the same failures, lives and
    energies equal to float32 rounding (rtol 1e-5, 100 float32 eps); a grid index could
    only flip on an exact tie of two logits. A run trained with a probe-reading error
    is evaluated on the clean reading, and one trained with a failure price is scored
    by the env's own return (the returns of the unpriced wrapper)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    make = VARIANTS[variant][3]
    kw = dict(KW)
    d = train(
        variant,
        env_id=ENV,
        n_timesteps=8,
        seed=0,
        out_dir=tmp_path,
        env_kwargs_override=kw,
        hyperparams_path=_small_hp(tmp_path, variant),
    )
    agent, env, cfg = load_agent(d)
    assert cfg["training_env"] == {"kind": "commit_vector", "first_unit_seed": COMMIT_SEED_START}
    units = [HELD_OUT_SEED_START + k for k in range(3)]
    r = UnitRunner(ENV, cfg["env_kwargs"])
    vec, _ = r.run(units, agent.batched())
    r.close()
    venv = VecNormalize.load(str(d / "vecnormalize.pkl"), DummyVecEnv([make]))
    venv.training = False
    w = make()
    for k, s in enumerate(units):
        o, _ = w.reset(seed=s)
        a, _ = agent.model.predict(venv.normalize_obs(o[None]), deterministic=True)
        _, ret, _, _, info = w.step(a[0])
        row = vec.iloc[k]
        assert row["failed"] == (info["failure"] is not None)
        np.testing.assert_allclose(row["life_h"], info["operating_hours"], rtol=1e-5)
        np.testing.assert_allclose(row["energy_kwh"], info["energy_kwh"], rtol=1e-5)
        np.testing.assert_allclose(row["return_kwh"], ret, rtol=1e-5)
    w.close()


def _small_hp(tmp_path, variant="ppo_commit"):
    import yaml

    hp = load_hyperparams(variant)
    hp.update(n_envs=4, n_steps=2, batch_size=8, n_epochs=1)
    p = tmp_path / f"{variant}_small.yml"
    p.write_text(yaml.safe_dump({ENV: hp}))
    return p


def test_reading_error_offsets_the_ae_column_by_the_units_own_draw(coarse_env):
    """The training-time reading error is an offset of the AE column (the last) alone,
    by the draw of the unit's keyed generator: with and without it, the same unit's
    probe observations differ by exactly ``bias + sd * z``, ``z`` the first standard
    normal of ``default_rng([seed, PROBE_NOISE_KEY])`` (float32 rounding of the sum:
    rtol 1e-6), and not at all in the 28 vibration features."""
    from agents.policies import probe_error_rng

    clean, noisy = _wrapped_grid(), _wrapped_grid_noise()
    try:
        for s in (HELD_OUT_SEED_START, HELD_OUT_SEED_START + 1):
            o0, _ = clean.reset(seed=s)
            o1, _ = noisy.reset(seed=s)
            z = probe_error_rng(s).standard_normal()
            np.testing.assert_array_equal(o1[:-1], o0[:-1])
            np.testing.assert_allclose(
                o1[-1], np.float64(o0[-1]) + NOISE["ae_bias_db"] + NOISE["ae_noise_db"] * z,
                rtol=1e-6,
            )
    finally:
        clean.close()
        noisy.close()


def test_reading_error_has_the_asked_mean_and_spread():
    """Over 4000 units the offsets' mean is ``ae_bias_db`` within 4 standard errors
    (``sd / sqrt(n)`` = 0.020 dB: a false alarm once in 15,000 runs) and their standard
    deviation ``ae_noise_db`` within 4 of its standard errors (``sd / sqrt(2 n)``);
    distinct units draw distinct offsets."""
    from agents.policies import add_reading_error, probe_error_rng

    n = 4000
    err = (NOISE["ae_bias_db"], NOISE["ae_noise_db"])
    d = add_reading_error(np.zeros((n, 29)), [probe_error_rng(1_000_000 + k) for k in range(n)],
                          err)[:, -1]  # fmt: skip
    assert abs(d.mean() - err[0]) < 4 * err[1] / np.sqrt(n)
    assert abs(d.std(ddof=1) - err[1]) < 4 * err[1] / np.sqrt(2 * n)
    assert np.unique(d).size == n


def test_reading_error_is_sized_from_the_training_units():
    """``ppo_commit_grid_noise``'s error model is the full-minus-surrogate probe reading
    on the 100 baseline-tuning units (the committed ``probe_fidelity_tuning.json``), to
    the 0.01 dB the file quotes: not fitted on held-out units."""
    import json
    from pathlib import Path

    f = Path(__file__).resolve().parents[2] / "experiments/results/rl-commit-grid"
    rec = json.loads((f / "probe_fidelity_tuning.json").read_text())
    assert rec["units"] == "tuning" and rec["n_units"] == 100
    kw = dict(next(iter(load_hyperparams("ppo_commit_grid_noise")["env_wrapper"][0].values())))
    assert kw["ae_bias_db"] == round(rec["difference_db"]["mean"], 2)
    assert kw["ae_noise_db"] == round(rec["difference_db"]["sd"], 2)


def test_reading_error_refuses_what_it_cannot_do(coarse_env):
    """A clear error: out-of-range sizes name the parameter; the error needs the AE
    column; its generator needs a seeded first reset."""
    from simulator._validation import ValidationError

    env = gym.make(ENV, **KW)
    with pytest.raises(ValidationError, match="ae_noise_db=-1.0 dB is out of range"):
        ProbeThenCommit(env, ae_noise_db=-1.0)
    with pytest.raises(ValidationError, match="ae_bias_db"):
        ProbeThenCommit(env, ae_bias_db=float("nan"))
    w = ProbeThenCommit(env, ae_noise_db=1.0)
    with pytest.raises(ValueError, match="first reset seeded"):
        w.reset()
    w.close()
    plain = gym.make(ENV, **{**KW, "obs_mode": "features"})
    with pytest.raises(ValueError, match='obs_mode="features\\+ae"'):
        ProbeThenCommit(plain, ae_noise_db=1.0)
    with pytest.raises(ValueError, match='obs_mode="features\\+ae"'):
        BatchPipeline(NOISE_WRAPPERS).bind(plain)
    plain.close()


def test_failure_price_lowers_a_failed_lifes_reward_only(coarse_env):
    """The training-time price of a failure is a shift of the decision's reward by
    exactly ``-failure_price_kwh`` where the life ended in a failure (``terminated``),
    and nothing where it survived: with and without the price, the same unit under the
    same committed grid point has the same observation, energy, life and failure mode,
    and rewards that differ by the price or by 0 (the shift is one float64 subtraction:
    exact to the rounding of the 1e5-kWh-sized return, rtol 1e-12). The corner 3000 rpm /
    110 N m (grid index 24) fails within these 60-step lives and 1875 / 80 (index 7) survives
    on these units, so both branches are taken."""
    plain, priced = _wrapped_grid_noise(), _wrapped_grid_risk()
    branches = set()
    try:
        for s in (HELD_OUT_SEED_START, HELD_OUT_SEED_START + 1):
            for a in (7, 24):
                o0, _ = plain.reset(seed=s)
                o1, _ = priced.reset(seed=s)
                np.testing.assert_array_equal(o1, o0)
                _, r0, _, _, i0 = plain.step(a)
                _, r1, _, _, i1 = priced.step(a)
                assert i1["energy_kwh"] == i0["energy_kwh"]
                assert i1["operating_hours"] == i0["operating_hours"]
                assert i1["failure"] == i0["failure"]
                failed = i0["failure"] is not None
                branches.add(failed)
                np.testing.assert_allclose(
                    r1, r0 - PRICE["failure_price_kwh"] * failed, rtol=1e-12
                )
    finally:
        plain.close()
        priced.close()
    assert branches == {True, False}


def test_failure_price_is_validated_and_training_only(coarse_env):
    """A clear error names the parameter and its range (the wrapper and the batch
    pipeline alike); the pipeline carries the run's price (for the batched training env:
    evaluation scores the env's return, checked in
    ``test_trained_commit_agent_evaluates_as_trained``)."""
    from simulator._validation import ValidationError

    env = gym.make(ENV, **KW)
    with pytest.raises(ValidationError, match="failure_price_kwh=-1.0 kWh is out of range"):
        ProbeThenCommit(env, failure_price_kwh=-1.0)
    with pytest.raises(ValidationError, match="failure_price_kwh"):
        ProbeThenCommit(env, failure_price_kwh=float("inf"))
    bad = [("agents.policies.ProbeThenCommit", {**BASE, "failure_price_kwh": 2e7}),
           GRID_WRAPPERS[1]]  # fmt: skip
    with pytest.raises(ValidationError, match="failure_price_kwh=2"):
        BatchPipeline(bad).bind(env)
    assert BatchPipeline(RISK_WRAPPERS).bind(env).failure_price == PRICE["failure_price_kwh"]
    assert BatchPipeline(NOISE_WRAPPERS).bind(env).failure_price == 0.0
    env.close()


def test_binned_edges_are_the_ae_rules():
    """``ppo_commit_binned`` reads the AE rule's bins: its edges are the rule's
    (``edges_db`` of the committed ``baselines.json``, tuned on the 100 baseline-tuning
    units), exactly, so the agent and the rule decide from the same information."""
    import json
    from pathlib import Path

    rec = json.loads((Path(__file__).resolve().parents[2] / RULE_FILE).read_text())
    kw = dict(next(iter(load_hyperparams("ppo_commit_binned")["env_wrapper"][0].values())))
    assert kw["ae_bins_db"] == rec["ae_binned"]["edges_db"] == BINS["ae_bins_db"]
    assert load_hyperparams("ppo_commit_binned")["normalize"]["norm_obs"] is False


def test_binned_observation_is_the_one_hot_of_the_ae_bin(coarse_env):
    """With bin edges the decision sees exactly one 1, at the bin of the unbinned
    wrapper's mean AE reading of the same unit (``numpy.searchsorted``, right side, the
    rule's ``AEBinnedSetpoint`` convention: a reading on an edge goes up), and zeros
    elsewhere; the batch function agrees on the edge cases (below the first edge,
    on an edge, above the last)."""
    from agents.evaluation.baselines import AEBinnedSetpoint
    from agents.policies import commit_observation

    edges = BINS["ae_bins_db"]
    plain = _wrapped_grid()
    binned = _wrapped_binned()
    assert binned.observation_space.shape == (5,)
    seen = set()
    for s in range(COMMIT_SEED_START, COMMIT_SEED_START + 12):
        o, _ = plain.reset(seed=s)
        b, _ = binned.reset(seed=s)
        k = int(np.searchsorted(edges, float(o[-1]), side="right"))
        expect = np.zeros(5, dtype=np.float32)
        expect[k] = 1.0
        np.testing.assert_array_equal(b, expect)
        seen.add(k)
    assert len(seen) >= 2  # the readings of these units span more than one bin
    plain.close()
    binned.close()
    mean = np.array([[0.0, -3.0], [0.0, edges[1]], [0.0, 40.0]])
    got = commit_observation(mean, np.asarray(edges))
    np.testing.assert_array_equal(np.argmax(got, axis=1), [0, 2, 4])
    np.testing.assert_array_equal(got.sum(axis=1), [1.0, 1.0, 1.0])
    rule = AEBinnedSetpoint((1875.0, 80.0), 4, edges, [(1875.0, 80.0)] * 5)
    np.testing.assert_array_equal(
        np.argmax(got, axis=1), np.searchsorted(rule.edges, mean[:, -1], side="right")
    )


def test_binned_observation_refuses_what_it_cannot_do(coarse_env):
    """Clear errors naming ``ae_bins_db``: too few or too many edges, an edge out of
    range or not a number, edges not increasing, and no AE column to bin."""
    from simulator._validation import ValidationError

    env = gym.make(ENV, **KW)
    with pytest.raises(ValidationError, match="ae_bins_db has 0 edges; allowed 1 to 20"):
        ProbeThenCommit(env, ae_bins_db=[])
    with pytest.raises(ValidationError, match="allowed 1 to 20"):
        ProbeThenCommit(env, ae_bins_db=list(range(21)))
    with pytest.raises(ValidationError, match=r"ae_bins_db\[1\]=1000.0 dB is out of range"):
        ProbeThenCommit(env, ae_bins_db=[1.0, 1000.0])
    with pytest.raises(ValidationError, match=r"ae_bins_db\[0\]"):
        ProbeThenCommit(env, ae_bins_db=[float("nan")])
    with pytest.raises(ValidationError, match="must be increasing"):
        ProbeThenCommit(env, ae_bins_db=[2.0, 2.0])
    with pytest.raises(ValidationError, match="sequence of 1 to 20 edges"):
        ProbeThenCommit(env, ae_bins_db="1,2")
    env.close()
    plain = gym.make(ENV, **{**KW, "obs_mode": "features"})
    with pytest.raises(ValueError, match='obs_mode="features\\+ae"'):
        ProbeThenCommit(plain, ae_bins_db=[1.0])
    with pytest.raises(ValueError, match='obs_mode="features\\+ae"'):
        BatchPipeline(BINNED_WRAPPERS).bind(plain)
    plain.close()
