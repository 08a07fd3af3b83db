"""The decision-problem measurement (``agents.evaluation.decision``) against its
definitions, each recomputed here from independent runs of single set-points on v1."""

import numpy as np
import pytest

from agents.evaluation.baselines import ConstantSetpoint, SetpointGrid
from agents.evaluation.decision import constant_value_of_information, episode_lengths
from agents.evaluation.runner import UnitRunner
from tests.agents.conftest import COARSE

from .conftest import ENV_V1

LIMIT = 40  # steps: 1000 service hours, short enough for a fast test
UNITS = list(range(10_000, 10_006))


@pytest.fixture(scope="module")
def short_runner(coarse_env):
    r = UnitRunner(ENV_V1, {**COARSE, "max_episode_steps": LIMIT})
    yield r
    r.close()


def test_value_of_information_follows_its_definition(short_runner):
    """Best population constant = argmax over the grid of the mean over units; oracle =
    per unit the max over the grid; gain = oracle mean / best mean - 1. Recomputed from
    each grid point run on its own; the oracle bounds every constant (definition), and
    the means agree to float rounding (1e-12 relative: the same runs, summed in another
    order)."""
    grid = SetpointGrid(2, 2)
    res, table, long = constant_value_of_information(short_runner, UNITS, grid)
    runs = {p: short_runner.run(UNITS, ConstantSetpoint(*p))[0] for p in grid.points(
        short_runner.physics)}  # fmt: skip
    for key, sel in (("return_kwh", "by_return"), ("energy_kwh", "by_energy")):
        means = {p: df[key].mean() for p, df in runs.items()}
        best = max(means, key=means.get)
        per_unit = np.max(np.stack([df[key].to_numpy() for df in runs.values()]), axis=0)
        b = res[sel]["best_constant"]
        assert (b["speed_rpm"], b["load_nm"]) == best
        col = "mean_" + key
        assert b[col] == pytest.approx(means[best], rel=1e-12)
        assert res[sel]["oracle"][col] == pytest.approx(per_unit.mean(), rel=1e-12)
        assert res[sel]["gain"] == pytest.approx(per_unit.mean() / means[best] - 1.0, rel=1e-9)
        assert res[sel]["gain"] >= 0.0
        assert sum(p["units"] for p in res[sel]["oracle"]["setpoints"]) == len(UNITS)
    assert len(table) == 4 and len(long) == 4 * len(UNITS)


def test_episode_lengths_follow_their_definitions(short_runner):
    """The gentle hold (1500 rpm / 50 N m) keeps v1's bearings in full film (on the
    nominal unit the clearance grows by 0.1 um in 25,000 h), so within 1000 h no unit
    fails and every one reaches the 40-step limit: steps quartiles all 40, hours
    40 x 25 h, no failure, and energy = T omega t = 50 N m x 1500 rpm x pi/30 x 1000 h
    / 1000 = 7854 kWh exactly per
    unit. The harsh hold lives no longer (failure modes sum to the units)."""
    res = episode_lengths(short_runner, UNITS, policies=("gentle", "harsh"))
    g, h = res["gentle"], res["harsh"]
    assert g["steps"] == {"q25": 40.0, "median": 40.0, "q75": 40.0}
    assert g["hours"]["median"] == pytest.approx(40 * 25.0, rel=1e-12)
    assert g["share_time_limit"] == 1.0 and g["failure_modes"] == {"none": len(UNITS)}
    assert g["mean_energy_kwh"] == pytest.approx(50 * 1500 * np.pi / 30 * 1000 / 1000, rel=1e-9)
    assert h["steps"]["median"] <= g["steps"]["median"]
    assert sum(h["failure_modes"].values()) == len(UNITS)
    assert h["share_time_limit"] + h["failure_rate"] == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(ValueError, match=r"policy='nope' is not allowed"):
        episode_lengths(short_runner, UNITS, policies=("nope",))
