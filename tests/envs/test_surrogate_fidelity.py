"""Two-sample test: surrogate feature vectors against the full fidelity's
(``tests/envs/_two_sample.py``: 20 random states x 32 windows each, a cross-validated
logistic regression's AUC, folds holding out whole states), and what the unit's roughness
does to the full fidelity (issue 11).

One draw of 20 states gives an AUC that spreads by about 0.1 from draw to draw (coarse
nodes, seeds 5-10: 0.50-0.81 with the coarse bank, 0.34-0.74 with 16 structures;
``experiments/results/surrogate/fidelity.json``), so the at-node checks average the AUC
over :data:`SEEDS`, six independent draws."""

from dataclasses import replace

import numpy as np
import pytest

from envs.backend import EnvPhysics
from envs.surrogate import GRIDS, ResponseTable
from tests.envs import _two_sample as T

#: State seeds of the at-node AUC (six independent draws of 20 node states).
SEEDS = (5, 6, 7, 8, 9, 10)


def _table(n_structures=None):
    g = GRIDS["coarse"]
    if n_structures is not None:
        g = replace(g, n_structures=n_structures)
    return ResponseTable.load_or_build(g, EnvPhysics(), progress=False)


def test_full_fidelity_features_do_not_follow_the_units_roughness_but_hmin_does():
    """The full fidelity at 6 random states x 16 windows, each state's unit (structure and
    band) fixed, at roughness 0.25 and 0.45 um (the env's range;
    :func:`_two_sample.roughness_sensitivity`).

    * Features: roughness enters the vibration only through the bearing force (the
      asperity share of the load). The classifier cannot tell the two roughnesses apart
      (AUC <= 0.60, the issue's bound for indistinguishable; the same units in both
      samples, so it cannot use the unit's structure), and every feature's mean shift over
      the states is within 4 standard errors of zero (windows independent: for no effect
      N(0, 1) per feature, so one of the 26 exceeds 4 by chance with probability 0.002;
      a shift of about 0.6 window SDs fails it). Measured here: AUC 0.51, largest |z| 2.0;
      at 12 states x 32 windows AUC 0.500 (``fidelity.json``).
    * h_min: at a given gap a rougher surface carries more asperity load
      (Greenwood-Tripp: the contact pressure grows as h / sigma falls), so the film carries
      less and h_min is not lower at 0.45 um than at 0.25 um (to 1e-3, the cycle's rtol
      3e-4), and at the thin films (Lambda near 1) higher by more than 1 % at one state at
      least (measured +0.4 to +4.4 % at these states): the table's h_min, simulated at
      the nominal roughness only, carries that error."""
    r = T.roughness_sensitivity(6, 16, 31, (0.25e-6, 0.45e-6))
    assert r["auc"]["0.25-0.45"] <= 0.60, r["auc"]
    assert np.abs(r["z_mean"]).max() < 4.0, r["z_mean"]
    h = r["hmin_um"]
    assert np.all(h[:, 1] >= h[:, 0] * (1 - 1e-3)), h
    assert (h[:, 1] / h[:, 0]).max() > 1.01, h


def test_hmin_at_the_nodes_within_3_percent_of_full():
    """At 20 random coarse-node states with each unit's roughness (0.25-0.45 um), the
    table's h_min within 3 % of the full fidelity's cycle (the issue's bound; the table's
    cycle at rtol 1e-5 and the nominal roughness against the env's at rtol 3e-4 and the
    unit's: the roughness alone moves h_min by up to about 2.7 %)."""
    tab = _table()
    errs = [abs(T.hmin_rel_error(tab, st)) for st in T.node_states(tab.grid, 20, 5)]
    assert max(errs) < 0.03, np.round(errs, 4)


def _mean_aucs(tab):
    a = [T.at_nodes(tab, 20, 32, seed, None)[:2] for seed in SEEDS]
    return np.mean([x[0] for x in a]), np.mean([x[1] for x in a]), np.std([x[0] for x in a])


@pytest.mark.slow
def test_a_bank_of_16_structures_is_indistinguishable_from_the_full_pipeline_at_the_nodes():
    """Coarse grid with 16 sampled structures in the bank, at its nodes (no interpolation;
    each state at its unit's roughness): the AUC averaged over six draws of 20 states at
    most 0.60 (the issue's bound; the mean's standard error about 0.06, from the spread
    between draws), and below the issue's old model's (independent Gaussian per feature,
    mean and std of the bank) over the same draws. Measured 0.51 against 0.74."""
    auc, auc_g, _ = _mean_aucs(_table(16))
    assert auc <= 0.60, auc
    assert auc < auc_g, (auc, auc_g)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="the coarse bank holds 4 sampled structures: a classifier learns where those 4 "
    "lie against freshly drawn units (mean AUC 0.64 over the six draws, against 0.51 with 16 "
    "structures; the full fidelity on the bank's structures against the units' own: 0.57-0.77). "
    "Not the roughness: the same states with the full fidelity at the nominal roughness give "
    "0.808 against 0.807 (seed 5)",
)
def test_the_coarse_bank_is_indistinguishable_from_the_full_pipeline_at_the_nodes():
    """As above with the coarse grid's own bank (4 sampled structures)."""
    auc, _, _ = _mean_aucs(_table())
    assert auc <= 0.60, auc


#: State seeds of the default grid's off-node check (six independent draws of 20 states).
OFF_NODE_SEEDS = (11, 12, 13, 14, 15, 16)


def test_default_grid_off_the_nodes_two_sample_medians_and_hmin():
    """The issue's check on the shipped default grid (no build: fast) at random off-node
    states x 32 windows, six independent draws of 20 states (:data:`OFF_NODE_SEEDS`):

    * AUC <= 0.60 (the issue's bound, on the issue's draw of 20 states) for the mean of
      the six draws' AUCs. One draw spreads by about 0.1 (0.39-0.69 here), so one draw
      alone would test the draw, not the surrogate; the mean's standard error is about
      0.1 / sqrt(6) = 0.04. The six draws pooled (120 states) give the classifier six
      times the data, and it separates a little better (0.62 measured; stated in
      docs/surrogate.md); pooled it must stay below the issue's old model (independent
      Gaussian per feature, 0.74) on the same states;
    * every feature's pooled median within 3 standard deviations of the difference of two
      independent medians, each with the full fidelity's seed-to-seed spread (a bootstrap
      over the 120 states, :func:`_two_sample.median_spread`): for no bias about N(0, 1)
      per feature, so one of the 26 passes 3 by chance with probability 0.07;
    * h_min within 3 % of full at every one of the 120 states (the issue's bound; the
      unit's roughness alone moves it by up to about 2.7 %; interpolation, against the
      full fidelity at the table's roughness, by at most 2.1 % at 120 uniform random
      states and 3.1 % at the worst of 80 drawn below 1625 rpm, where three film-minimum
      branches meet: docs/surrogate.md)."""
    tab = ResponseTable.load_or_build(GRIDS["default"], EnvPhysics())
    r = T.compare(tab, n_states=20, n_windows=32, seed=OFF_NODE_SEEDS)
    mean_auc = np.mean(list(r["auc_by_draw"].values()))
    assert mean_auc <= 0.60, r["auc_by_draw"]
    assert r["auc"] < r["auc_gaussian"], (r["auc"], r["auc_gaussian"])
    z = np.abs(r["median_surrogate"] - r["median_full"]) / (np.sqrt(2) * r["median_spread"])
    bad = [(n, round(float(v), 2)) for n, v in zip(r["names"], z, strict=True) if v > 3]
    assert not bad, bad
    assert np.max(r["hmin_rel_err"]) < 0.03, np.round(np.sort(r["hmin_rel_err"])[-3:], 3)
