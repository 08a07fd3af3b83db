"""The AE-binned rule (probe at a set-point, then commit by the acoustic-emission level):
its definition, the exactness of its tuning, and the learning-free gain it must show on
held-out units (the baseline an agent on ``obs_mode="features+ae"`` has to beat)."""

import numpy as np
import pytest

from agents.evaluation.baselines import (
    AEBinnedSetpoint,
    SetpointGrid,
    tune_ae_binned,
    tune_best_constant,
)
from agents.evaluation.runner import UnitRunner
from tests.agents.conftest import COARSE

from .conftest import ENV_V1

AE = {"obs_mode": "features+ae"}


@pytest.fixture(scope="module")
def ae_runner(coarse_env):
    r = UnitRunner(ENV_V1, {**COARSE, **AE})
    yield r
    r.close()


def test_rule_probes_then_commits_by_its_bin(ae_runner):
    """Definition: the probe set-point for ``probe_steps`` actions after the reset
    observation (not counted), then the set-point of the bin of the mean reading
    (searchsorted, right side: a reading equal to an edge goes to the upper bin)."""
    from agents.evaluation.baselines import _action

    env = ae_runner.single_env()
    sps = [(3000.0, 110.0), (2250.0, 80.0), (1500.0, 50.0)]
    pol = AEBinnedSetpoint((1875.0, 80.0), 2, [10.0, 20.0], sps)
    pol.start(env, [0, 1, 2])
    probe = _action(env, 1875.0, 80.0)
    obs = np.zeros((3, 29))
    obs[:, -1] = [99.0, 99.0, 99.0]  # the reset observation: ignored
    np.testing.assert_array_equal(pol.act(obs), np.tile(probe, (3, 1)))
    readings = [[5.0, 10.0, 30.0], [5.0, 30.0, 10.0]]  # means 5, 20 (an edge), 20
    for r in readings:
        obs[:, -1] = r
        a = pol.act(obs)
    np.testing.assert_array_equal(pol.probe_level, [5.0, 20.0, 20.0])
    want = np.stack([_action(env, *sps[0]), _action(env, *sps[2]), _action(env, *sps[2])])
    np.testing.assert_array_equal(a, want)
    obs[:, -1] = [90.0, -5.0, 0.0]  # committed: later readings change nothing
    np.testing.assert_array_equal(pol.act(obs), want)


def test_rule_refuses_what_it_cannot_read(ae_runner, runner):
    with pytest.raises(ValueError, match="features\\+ae"):
        AEBinnedSetpoint((1875.0, 80.0), 2, [], [(1500.0, 50.0)]).start(runner.single_env(), [0])
    with pytest.raises(ValueError, match="increasing"):
        AEBinnedSetpoint((1875.0, 80.0), 2, [3.0, 1.0], [(1500.0, 50.0)] * 3)
    with pytest.raises(ValueError, match="bins"):
        AEBinnedSetpoint((1875.0, 80.0), 2, [3.0], [(1500.0, 50.0)])
    with pytest.raises(ValueError, match="probe_steps"):
        AEBinnedSetpoint((1875.0, 80.0), 0, [], [(1500.0, 50.0)])


def test_tuning_is_exact_on_the_training_units(ae_runner):
    """The tuning's claim: a unit's result under the tuned rule is its entry of the
    "probe, then p" table for its bin's set-point, bit for bit (the probe phase is the
    same in every run), and each bin takes its units' best mean column."""
    train = list(range(10_000, 10_012))
    grid = SetpointGrid(2, 2)
    pol, rec = tune_ae_binned(ae_runner, train, (2250.0, 80.0), grid=grid, n_bins=(1, 2), folds=2)
    df, _ = ae_runner.run(train, pol)
    energy = np.asarray(rec["energy_kwh"])
    lv = np.array([np.inf if v is None else v for v in rec["probe_levels_db"]])
    k = np.searchsorted(np.asarray(rec["edges_db"]), lv, side="right")
    col = [rec["setpoints"].index(list(pol.setpoints[b])) for b in k]
    np.testing.assert_array_equal(df["energy_kwh"].to_numpy(), energy[np.arange(len(train)), col])
    for b in range(len(pol.setpoints)):
        m = k == b
        if m.any():
            assert (
                energy[m].mean(axis=0)[col[int(np.flatnonzero(m)[0])]]
                == energy[m].mean(axis=0).max()
            )
    assert rec["n_bins"] in (1, 2)


def test_ae_rule_beats_the_best_constant_on_held_out_units():
    """The learning-free result the AE channel allows (experiments/results/rl/
    ae_baseline.md at full size: +42,000 kWh IQM on 100 held-out units, CI above 0):
    tuned on 60 training units on a 3 x 3 grid, the rule beats the best constant of the
    same grid and units on 60 held-out units, the stratified bootstrap 95 % CI of the IQM
    gain above 0 (the measured gain at this size, +133,000 kWh, is about 5 of its
    bootstrap standard errors), with no higher failure rate."""
    from agents.evaluation.stats import iqm_difference_ci

    train = list(range(10_000, 10_060))
    held = list(range(1_000_000, 1_000_060))
    grid = SetpointGrid(3, 3)
    with UnitRunner(ENV_V1, AE) as r:
        bc, _ = tune_best_constant(r, train, grid)
        pol, _ = tune_ae_binned(
            r, train, (bc.speed_rpm, bc.load_nm), grid=grid, n_bins=(1, 2, 3, 4)
        )
        a, _ = r.run(held, pol)
        b, _ = r.run(held, bc)
    _, ci = iqm_difference_ci(
        a["energy_kwh"].to_numpy()[None], b["energy_kwh"].to_numpy()[None],
        rng=np.random.default_rng(1), n_boot=2000,
    )  # fmt: skip
    assert ci[0] > 0.0
    assert a["failed"].mean() <= b["failed"].mean()


def test_protocol_runs_the_rule_as_tuned_here(coarse_env, tmp_path):
    """``run_protocol(..., baselines=(..., "ae_binned"))`` probes at the best constant it
    tuned and records the rule ``tune_ae_binned`` gives on the same training units (the
    same edges and set-points), and the held-out row is that rule's run: identical
    per-unit energies. Without ``best_constant`` it refuses."""
    from agents.evaluation.protocol import held_out_seeds, run_protocol, train_seeds

    kw = {**COARSE, **AE, "max_episode_steps": 120}
    grid = SetpointGrid(2, 2)
    out = tmp_path / "p"
    run_protocol(
        (), ("best_constant", "ae_binned"), n_units=6, out_dir=out, env_id=ENV_V1,
        env_kwargs=kw, n_train_units=10, grid=grid, n_trajectories=0, n_boot=200,
        figures=False,
    )  # fmt: skip
    import json

    import pandas as pd

    tuned = json.loads((out / "baselines.json").read_text())
    bc = tuned["best_constant"]
    r = UnitRunner(ENV_V1, kw)
    try:
        pol, rec = tune_ae_binned(
            r, train_seeds(10), (bc["speed_rpm"], bc["load_nm"]), grid=grid
        )
        want, _ = r.run(held_out_seeds(6), pol)
    finally:
        r.close()
    assert tuned["ae_binned"]["probe"] == [bc["speed_rpm"], bc["load_nm"]]
    assert tuned["ae_binned"]["edges_db"] == rec["edges_db"]
    assert tuned["ae_binned"]["bin_setpoints"] == rec["bin_setpoints"]
    units = pd.read_csv(out / "units.csv")
    got = units[units.policy == "ae_binned"].sort_values("unit_seed")
    np.testing.assert_array_equal(got["energy_kwh"].to_numpy(), want["energy_kwh"].to_numpy())
    with pytest.raises(ValueError, match="add best_constant"):
        run_protocol((), ("ae_binned",), out_dir=tmp_path / "q", env_kwargs=kw)
