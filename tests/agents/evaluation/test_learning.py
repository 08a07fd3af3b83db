"""A learning signal on v1: PPO beats the random policy on fixed held-out units.

PPO with the packaged v1 hyperparameters (``agents/hyperparams/ppo.yml``), 8192 timesteps
(two rollouts of 8 envs x 512 steps) on the coarse surrogate of ``bigend/BearingWear-v1``
with 200-step episodes (5000 service hours), evaluated with deterministic actions on 40
fixed units (reset seeds 900000-900039, disjoint from the training envs' seeds 0-7)
against the uniform random policy on the same units. The margin is judged by the noise:
the stratified bootstrap 95 % CI of the IQM return difference (units paired) must exclude
0. Measured (shared 2-core machine, coarse table, the packaged v1 block: action std
0.22, gamma 0.999) for training seeds 0, 1, 2: +17,500, +18,100, +18,000 kWh with CIs
[+7,800, +25,000], [+8,100, +25,300], [+8,400, +25,100] (IQM random -3,800 kWh; a
failure costs 20,000 kWh): the lower bounds sit about 8,000 kWh above zero.

What this does and does not show: at this budget the deterministic policy stays near its
initial mean action (the mid set-point, 2250 rpm / 80 N m), whose IQM return on these
units (13,600 kWh) is itself far above random's. Against the mid set-point the same runs
give +40 [-330, +280], +700 [-40, +1,210] and +560 [-140, +1,230] kWh: not
distinguishable from the starting point. The test guards the training and evaluation
plumbing end to end (normalisation, deterministic actions, reload) and that training
does not destroy the start; beating the best constant set-point is the results' job
(``experiments/rl_results.py``).
"""

import numpy as np
import pytest

from agents.evaluation.baselines import UniformRandom
from agents.evaluation.runner import SB3Policy, UnitRunner
from agents.evaluation.stats import iqm_difference_ci
from agents.train import load_agent, train
from tests.agents.conftest import COARSE

from .conftest import ENV_V1

KW = {**COARSE, "max_episode_steps": 200}
UNITS = list(range(900_000, 900_040))


@pytest.fixture(scope="module")
def eval_runner(coarse_env):
    r = UnitRunner(ENV_V1, KW)
    yield r
    r.close()


def _margin(runner, run_dir, seed):
    agent, _, _ = load_agent(run_dir, env=runner.single_env())
    ppo, _ = runner.run(UNITS, SB3Policy(agent.model, agent.vecnormalize))
    rnd, _ = runner.run(UNITS, UniformRandom(0))
    return _return_gain(ppo, rnd, seed)


def _return_gain(x, y, seed):
    """IQM return of the per-unit table ``x`` minus ``y`` (units paired) and the stratified
    bootstrap 95 % CI, 2000 replicates seeded by ``seed``."""
    return iqm_difference_ci(
        x["return_kwh"].to_numpy(),
        y["return_kwh"].to_numpy(),
        rng=np.random.default_rng(seed),
        n_boot=2000,
    )


def test_ppo_beats_random_on_held_out_units(eval_runner, tmp_path):
    d = train(
        "ppo", env_id=ENV_V1, n_timesteps=8192, seed=0, out_dir=tmp_path, env_kwargs_override=KW
    )
    diff, (lo, hi) = _margin(eval_runner, d, 0)
    assert lo > 0.0, f"IQM return gain over random {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_ppo_beats_random_other_seeds(eval_runner, tmp_path, seed):
    """The same for training seeds 1 and 2 (robustness across seeds)."""
    d = train(
        "ppo", env_id=ENV_V1, n_timesteps=8192, seed=seed, out_dir=tmp_path, env_kwargs_override=KW
    )
    diff, (lo, hi) = _margin(eval_runner, d, seed)
    assert lo > 0.0, f"IQM return gain over random {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"


#: ppo_commit's learning check: features+ae on the coarse table, 200-step lives (5000 h)
COMMIT_KW = {**COARSE, "obs_mode": "features+ae", "max_episode_steps": 200}
COMMIT_UNITS = list(range(900_000, 900_100))


#: per-unit tables of the commit runs of this module, by (variant, seed, decisions, units):
#: a run is deterministic in these, so two checks of one run share its training
_COMMIT_TABLES = {}


def _commit_tables(tmp_path, seed, variant="ppo_commit", n_timesteps=4096, units=None):
    """Per-unit tables of an ``n_timesteps``-decision ``variant`` run (training seed
    ``seed``) and of the best constant, 1875 rpm / 80 N m (``ppo_commit``'s starting
    point), on fixed units (``units``, default :data:`COMMIT_UNITS`)."""
    from agents.evaluation.baselines import ConstantSetpoint

    units = COMMIT_UNITS if units is None else units
    key = (variant, seed, n_timesteps, tuple(units))
    if key not in _COMMIT_TABLES:
        r = UnitRunner(ENV_V1, COMMIT_KW)
        try:
            d = train(
                variant, env_id=ENV_V1, n_timesteps=n_timesteps, seed=seed, out_dir=tmp_path,
                env_kwargs_override=COMMIT_KW,
            )  # fmt: skip
            agent, _, _ = load_agent(d, env=r.single_env())
            ag, _ = r.run(units, agent.batched())
            bc, _ = r.run(units, ConstantSetpoint(1875.0, 80.0))
        finally:
            r.close()
        _COMMIT_TABLES[key] = (ag, bc)
    return _COMMIT_TABLES[key]


def _commit_margin(tmp_path, seed, variant="ppo_commit", n_timesteps=4096, units=None):
    """IQM return of a ``variant`` run minus that of the best constant on fixed units
    (paired; :func:`_commit_tables`), with the stratified bootstrap 95 % CI."""
    ag, bc = _commit_tables(tmp_path, seed, variant, n_timesteps, units)
    return _return_gain(ag, bc, seed)


def test_ppo_commit_beats_its_starting_point(coarse_env, tmp_path):
    """Probe, then commit (``ppo_commit``, features+ae): a fresh policy's deterministic
    action is the residual base, 1875 rpm / 80 N m, so on these units the untrained agent
    *is* that constant; after 4096 decisions (4 PPO updates of 256 units x 4; about 12 s
    here) it must beat it beyond the noise: the CI of the IQM return gain (units paired)
    excludes 0. Measured (shared 2-core machine, coarse table) for training seeds 0, 1,
    2: +14,189 [+3,659, +26,074], +14,508 [+4,043, +26,429], +14,356 [+3,306, +25,365]
    kWh (the constant fails 52 of these 100 short lives, the agent 3-5): the lower
    bounds sit 3,300-4,000 kWh above zero. The full-scale result (held out, 5 seeds,
    against the tuned AE rule and the oracle) is ``experiments/results/rl-commit/``."""
    diff, (lo, hi) = _commit_margin(tmp_path, 0)
    assert lo > 0.0, f"IQM return gain over the start {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_ppo_commit_beats_its_starting_point_other_seeds(coarse_env, tmp_path, seed):
    """The same for training seeds 1 and 2 (robustness across seeds)."""
    diff, (lo, hi) = _commit_margin(tmp_path, seed)
    assert lo > 0.0, f"IQM return gain over the start {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"


#: ppo_commit_grid's check: 200 units (900000-900199), as the gain over the best constant
#: is smaller than ppo_commit's over its start and 100 units' CI is about +-12,000 kWh wide
GRID_UNITS = list(range(900_000, 900_200))


#: the grid agents held to the check below
GRID_VARIANTS = ["ppo_commit_grid", "ppo_commit_grid_noise", "ppo_commit_binned"]


@pytest.mark.parametrize("variant", GRID_VARIANTS)
def test_ppo_commit_grid_beats_the_best_constant(coarse_env, tmp_path, variant):
    """Probe, then commit on the 5 x 5 grid (``ppo_commit_grid``, features+ae): a fresh
    policy is uniform over the 25 set-points, one of which is the best constant 1875 rpm /
    80 N m; after 8192 decisions (8 PPO updates of 256 units x 4; about 25 s here) it must
    beat that constant beyond the noise on 200 fixed units (the CI of the paired IQM
    return gain excludes 0): the learned map from the probe reading to a grid point is
    worth more than the best single grid point. Measured (shared 2-core machine, coarse
    table) for training seeds 0, 1, 2: +11,820 [+3,150, +20,616], +9,863 [+994, +18,848],
    +11,019 [+2,769, +19,993] kWh; on the first 100 of these units seed 1's lower bound
    was -705 (the reason for 200). The full-scale result (held out, 5 seeds, against the
    tuned AE rule and the oracle, and at full fidelity) is
    ``experiments/results/rl-commit-grid/``.

    ``ppo_commit_grid_noise``: the same agent trained on a probe AE reading offset by
    Normal(-0.22, 1.28) dB per unit (the full-minus-surrogate error of the training
    units), evaluated on the clean reading, must pass the same check: the noise blurs the
    context, and what is learned through it must still be worth more than the best single
    grid point. Measured for training seeds 0, 1, 2: +11,032 [+3,245, +19,273], +9,507
    [+549, +18,494], +10,537 [+2,130, +19,549] kWh (356 to 788 below the clean-trained
    agent's on the same seeds); full scale: ``experiments/results/rl-commit-grid-noise/``.

    ``ppo_commit_binned``: the same decision seeing only the one-hot of the AE rule's
    bin of the reading (5 bins, the rule's edges, tuned on the default table's training
    units), so what it learns is a grid point per bin: that must also be worth more than
    the best single grid point. Measured for training seeds 0, 1, 2: +12,219 [+4,964,
    +20,315], +12,219 [+4,591, +19,788], +11,977 [+4,138, +20,244] kWh (seeds 0 and 1
    chose the same five points; 31 failures of 200 against the constant's 101); full
    scale: ``experiments/results/rl-commit-binned/``."""
    diff, (lo, hi) = _commit_margin(tmp_path, 0, variant, 8192, GRID_UNITS)
    assert lo > 0.0, f"IQM return gain over 1875/80 {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"


@pytest.mark.slow
@pytest.mark.parametrize("variant", GRID_VARIANTS)
@pytest.mark.parametrize("seed", [1, 2])
def test_ppo_commit_grid_beats_the_best_constant_other_seeds(coarse_env, tmp_path, seed, variant):
    """The same for training seeds 1 and 2 (robustness across seeds)."""
    diff, (lo, hi) = _commit_margin(tmp_path, seed, variant, 8192, GRID_UNITS)
    assert lo > 0.0, f"IQM return gain over 1875/80 {diff:.0f} kWh, CI [{lo:.0f}, {hi:.0f}]"


def _fewer_failures(tmp_path, seed):
    """Units (of :data:`GRID_UNITS`) that the ``ppo_commit_grid_noise`` run of ``seed``
    fails and the ``ppo_commit_grid_risk`` run of the same seed survives, and the other
    way, and the one-sided exact sign test's p-value on those discordant units."""
    from scipy.stats import binomtest

    noise, _ = _commit_tables(tmp_path, seed, "ppo_commit_grid_noise", 8192, GRID_UNITS)
    risk, _ = _commit_tables(tmp_path, seed, "ppo_commit_grid_risk", 8192, GRID_UNITS)
    fn, fr = noise["failed"].to_numpy(), risk["failed"].to_numpy()
    b, c = int((fn & ~fr).sum()), int((fr & ~fn).sum())
    p = binomtest(b, b + c, 0.5, alternative="greater").pvalue if b + c else 1.0
    return b, c, p


def test_failure_price_makes_the_grid_agent_fail_less(coarse_env, tmp_path):
    """``ppo_commit_grid_risk`` is ``ppo_commit_grid_noise`` with a failure priced at a
    further 80,000 kWh in training; trained on the same seed and budget (8192 decisions)
    it must fail fewer of the 200 fixed units, beyond the noise: of the units where the
    two runs differ, the priced run must survive where the unpriced fails more often than
    a fair coin would give (one-sided exact sign test, p < 0.01: a false alarm once in
    100 if the price changed nothing). Measured (shared 2-core machine, coarse table,
    200-step lives) for training seeds 0, 1, 2: 21 -> 12, 29 -> 14 and 17 -> 14 failures,
    discordant units 9-0, 15-0 and 3-0 (p = 0.002, 3e-5, 0.125). What the price costs at
    this budget: mean energy 51,902 / 49,593 / 51,113 kWh against the unpriced runs'
    61,137 / 58,772 / 62,287 (the constant 1875 rpm / 80 N m: 50,638), so the priced run
    does not beat that constant's return beyond the noise here (its gains' CIs contain
    0), and the check is the failures. Full scale: ``experiments/results/rl-commit-grid-risk/``."""
    b, c, p = _fewer_failures(tmp_path, 0)
    assert p < 0.01, f"priced run survives where the unpriced fails on {b} units, {c} the other way"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_failure_price_makes_the_grid_agent_fail_less_other_seeds(coarse_env, tmp_path, seed):
    """The direction for training seeds 1 and 2: more units saved by the price than lost
    (seed 2's 3-0 is not significant alone, p = 0.125; the sign test at p < 0.01 is
    seed 0's)."""
    b, c, _ = _fewer_failures(tmp_path, seed)
    assert b > c, f"priced run survives where the unpriced fails on {b} units, {c} the other way"
