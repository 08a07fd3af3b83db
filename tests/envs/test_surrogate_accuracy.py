"""The surrogate's wear rate between the table nodes against the full simulator (the
shipped default table: about 3 s)."""

import math

import numpy as np

from envs.backend import EnvPhysics
from envs.surrogate import GRIDS, ResponseTable
from simulator.bearing.wear import mixed_wear_rate
from simulator.dynamics.cycle import simulate
from simulator.params import OperatingPoint, default_preset

# Floor of the comparison: the wear rate that takes a nominal bearing (c0 = 100 um, D = 48
# mm, L = 20 mm) from c0 to the 4 c0 failure limit in the 1000-step (1000 h) time limit:
# pi D L (3 c0) / 1000 h = 0.905 mm^3/h. A rate error within 5 % of this floor moves the
# clearance reached at the time limit by under 5 % of the growth to failure, so below
# the floor the error is judged against it instead of against a rate that hardly wears.
R_FLOOR = math.pi * 0.048 * 0.020 * 3 * 100e-6 / (1000 * 3600.0)  # [m^3/s]


def test_surrogate_wear_rate_between_nodes_within_5_percent():
    """80 random points over the whole domain (uniform speed, load and viscosity;
    log-uniform clearance 100-450 um and roughness 0.25-0.45 um; two samples drawn after
    the grid and the interpolation were fixed), none on a node: the default table's
    interpolated wear rate against the full simulator's (the table's own pipeline: cold
    start, rtol 1e-5, arc quadrature), the error judged against max(rate, floor): within
    5 % everywhere (measured at most 3.0 %), and no bias: median ratio within 1 % of 1
    (measured 0.999). Not everywhere, though: over another 320 points (seeds 1-8, sixth
    session) one reaches 5.6 % (2008 rpm, 81 N m, 138 um, 8.7 mPa s, 0.26 um: thin
    viscosity and smooth surfaces, where the rate varies fastest between the nodes), the
    next 3.3 %, on this table and the one before it alike."""
    tab = ResponseTable.load_or_build(GRIDS["default"], EnvPhysics(), progress=False)
    errors, ratios = [], []
    for seed in (21, 42):
        rng = np.random.default_rng(seed)
        for _ in range(40):
            s, q = rng.uniform(1500, 3000), rng.uniform(50, 110)
            c = math.exp(rng.uniform(math.log(100e-6), math.log(450e-6)))
            mu = rng.uniform(0.008, 0.015)
            sig = math.exp(rng.uniform(math.log(0.25e-6), math.log(0.45e-6)))
            p = default_preset(
                bearing__clearance=c,
                bearing__viscosity=mu,
                surface__roughness=sig,
                solver__rtol=1e-5,
            )
            full = mixed_wear_rate(simulate(OperatingPoint(s, q), p))
            sur = float(tab.query([s], [q], [c], [mu], [sig])["wear_rate"][0])
            errors.append(abs(sur - full) / max(full, R_FLOOR))
            if full > R_FLOOR:
                ratios.append(sur / full)
    assert max(errors) < 0.05, np.sort(errors)[-3:]
    assert len(ratios) >= 50  # most of the domain wears faster than the floor
    assert abs(float(np.median(ratios)) - 1.0) < 0.01
