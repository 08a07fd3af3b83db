"""The cycle driver with the FD Reynolds film in the loop: ``force_model="reynolds"``.

Booker's mobility method (massless journal, as ``dynamics="mobility"`` in
:func:`simulator.dynamics.cycle.simulate`) with the film force of
:class:`simulator.bearing.reynolds_film.ReynoldsFilm` at every stage, instead of a
closed form or the finite table: at each RK4 stage the squeeze velocity ``v_s`` is found
whose FD film force plus the Greenwood-Tripp asperity force (when in the loop) balances
the rigid slider-crank load.

Only the mobility dynamics is supported: the coupled model would need the film force
and its Jacobians at every Rosenbrock stage of steps down to 1e-6 rad, i.e. 10^4-10^5 FD
solves per cycle, and its stiff error control is not meaningful on a film force that is
only piecewise smooth in the state (the pressurised set of grid nodes jumps).
"""

from __future__ import annotations

import math
import time

import numpy as np

from simulator._validation import check_range
from simulator.bearing.reynolds_film import (
    REYNOLDS_N_THETA,
    REYNOLDS_N_Z,
    REYNOLDS_STEP_DEG,
    ReynoldsFilm,
    _orbit,
)
from simulator.params import OperatingPoint, SimulationParams

__all__ = [
    "simulate_reynolds",
]


def simulate_reynolds(
    op: OperatingPoint,
    params: SimulationParams,
    ncyc: int,
    *,
    n_theta: int = REYNOLDS_N_THETA,
    n_z: int = REYNOLDS_N_Z,
    step_deg: float = REYNOLDS_STEP_DEG,
    initial_state: np.ndarray | None = None,
):
    """One engine cycle with the FD Reynolds film in the loop (mobility dynamics).

    Parameters
    ----------
    op, params : OperatingPoint, SimulationParams
        As :func:`simulator.dynamics.cycle.simulate`; ``params.options.dynamics`` must be
        ``"mobility"``.
    ncyc : int
        Cycles integrated (warm-up plus the reported one).
    n_theta, n_z : int
        FD grid (see :class:`ReynoldsFilm`).
    step_deg : float
        Crank-angle step of the rigid-engine table, the RK4 integration and the
        output [deg]; must divide 720. (The closed-form mobility default is 2 deg,
        ``SolverParams.mobility_points``; the FD film makes each stage about 1 ms.)
    initial_state : ndarray, optional
        As for :func:`~simulator.dynamics.cycle.simulate`: only ``ex, ey`` (entries 1, 2) are
        used; the centred journal otherwise.

    Returns
    -------
    CycleResult
        The same fields as the mobility branch of :func:`simulator.dynamics.cycle.simulate`
        (``stats`` adds the FD grid, factorizations and Newton iterations).
    """
    from simulator.dynamics.param_vector import parameter_vector
    from simulator.dynamics.result import CycleResult, SimulationError, _derive
    from simulator.engine.combustion import calibrate_pressure
    from simulator.engine.rigid import _initial_speed, rigid_engine_cycle
    from simulator.layout import PI

    t0 = time.perf_counter()
    if params.options.dynamics != "mobility":
        raise ValueError(
            "force_model='reynolds' (the FD Reynolds solver in the loop) is supported with "
            f"dynamics='mobility' only, got dynamics={params.options.dynamics!r}; use "
            "force_model='finite' (the FD-computed table) for the coupled dynamics"
        )
    ncyc = int(check_range("ncyc", ncyc, 1, 1000))
    step_deg = check_range("step_deg", step_deg, 0.1, 30.0, unit="deg")
    n = int(round(720.0 / step_deg))
    if abs(n * step_deg - 720.0) > 1e-9:
        raise ValueError(f"step_deg={step_deg} must divide 720")
    pres = calibrate_pressure(op, params.engine, params.combustion, params.friction)
    table = np.ascontiguousarray(pres.p)
    P = parameter_vector(params, op)
    bp = params.bearing
    film = ReynoldsFilm(bp.radius, bp.length, bp.clearance, bp.viscosity, n_theta, n_z)
    theta_end = 4.0 * math.pi * ncyc
    theta_out = np.linspace(theta_end - 4.0 * math.pi, theta_end, n + 1)
    w0 = _initial_speed(P, table, op.omega)
    T, _ = rigid_engine_cycle(0.0, w0, 0.0, n, P, table)
    scale = P[PI["film_scale"]]
    wbar = 0.5 * (-T[:n, 1] - T[:n, 5])
    dtdk = (4.0 * math.pi / n) / T[:n, 1]
    e0 = (0.0, 0.0) if initial_state is None else np.asarray(initial_state, float)[1:3]
    E, iters, calls = _orbit(film, -T[:n, 3] / scale, -T[:n, 4] / scale, wbar, dtdk, ncyc, P, e0)
    w, z, t = T[:, 1], T[:, 7], T[:, 6] + (ncyc - 1) * T[-1, 6]
    ex, ey = E[:, 0], E[:, 1]
    wb = np.concatenate((wbar, wbar[:1]))
    dex = E[:, 2] - wb * ey
    dey = E[:, 3] + wb * ex
    rigid = (-T[:, 3], -T[:, 4], T[:, 5])
    res = _derive(theta_out, w, ex, ey, dex, dey, z, t, P, table, params, rigid)
    for name in ("fx", "fy", "hmin", "crank_speed"):
        if not np.all(np.isfinite(res[name])):
            raise SimulationError(f"non-finite {name} in the simulated cycle")
    s0 = np.array([w[0], ex[0], ey[0], dex[0], dey[0], z[0], t[0]])
    s1 = np.array([w[-1], ex[-1], ey[-1], dex[-1], dey[-1], z[-1], t[-1]])
    stats = {
        "steps": int(ncyc * n),
        "rejected": 0,
        "fd_grid": (film.n_theta, film.n_z),
        "factorizations": int(film.n_factorizations),
        "newton_iterations": int(iters),
        "stage_solves": int(calls),
    }
    return CycleResult(
        **res,
        op=op,
        params=params,
        pressure=pres,
        h_min_fine=math.inf,
        h_min_fine_deg=0.0,
        state_start=s0,
        state_end=s1,
        stats=stats,
        wall_s=time.perf_counter() - t0,
    )
