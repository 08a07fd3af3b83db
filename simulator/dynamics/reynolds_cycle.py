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

Worn bore: ``wear_depth`` (a depth profile over the shell angle, carried by the shell,
which is fixed to the connecting rod) is mapped at every stage to the FD solver's
global angles through the rod angle (:class:`~simulator.bearing.reynolds_film.WornBore`),
so that the film operator, the wedge of the worn profile (driven by
``omega_j - omega_b``, :meth:`~simulator.bearing.reynolds_film.ReynoldsFilm.bases_worn`)
and the Greenwood-Tripp asperity force all see ``h = c + delta - e . n``.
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
    WEAR_DEPTH_MAX_C,
    ReynoldsFilm,
    WornBore,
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
    wear_depth: np.ndarray | None = None,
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
    wear_depth : ndarray (n_shell,), optional
        Worn depth of the shell [m] at the shell angles ``360 k / n_shell`` deg (the
        convention of :func:`simulator.bearing.wear.cycle_wear` and of
        ``CycleResult.hmin_shell_deg``: counter-clockwise from the rod axis pointing at
        the piston pin), linear in between; ``n_shell >= 8``, finite, ``0 <= delta <=``
        :data:`~simulator.bearing.reynolds_film.WEAR_DEPTH_MAX_C` ``c``. The bore is
        ``h = c + delta - e . n`` with ``c = params.bearing.clearance`` the unworn
        clearance. None, or all zeros, is the round bore (the same arithmetic, bit for
        bit).

    Returns
    -------
    CycleResult
        The same fields as the mobility branch of :func:`simulator.dynamics.cycle.simulate`
        (``stats`` adds the FD grid, factorizations and Newton iterations). On a worn
        bore ``hmin`` is the worn film's minimum over the shell,
        ``min (c + delta - e cos(psi - psi_e))`` (exact for the piecewise-linear
        profile), ``hmin_shell_deg`` its shell angle, ``eccentricity`` still ``e / c``;
        ``stats["wear_depth"]`` holds the profile and ``stats["e_shell_deg"]`` the shell
        angle ``psi_e`` of the eccentricity (what ``hmin_shell_deg`` is on a round bore),
        which :func:`~simulator.bearing.wear.cycle_wear` reads.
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
    depth = _check_wear_depth(wear_depth, params.bearing.clearance)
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
    worn = None
    if depth is not None:
        bore = WornBore(depth, film, P[PI["R"]], P[PI["b"]])
        worn = (bore, -T[:n, 1] + T[:n, 5])  # omega_j - omega_b = -theta_dot + phi_dot
    E, iters, calls = _orbit(
        film, -T[:n, 3] / scale, -T[:n, 4] / scale, wbar, dtdk, ncyc, P, e0, worn=worn
    )
    w, z, t = T[:, 1], T[:, 7], T[:, 6] + (ncyc - 1) * T[-1, 6]
    ex, ey = E[:, 0], E[:, 1]
    wb = np.concatenate((wbar, wbar[:1]))
    dex = E[:, 2] - wb * ey
    dey = E[:, 3] + wb * ex
    rigid = (-T[:, 3], -T[:, 4], T[:, 5])
    res = _derive(theta_out, w, ex, ey, dex, dey, z, t, P, table, params, rigid)
    stats_worn = {}
    if depth is not None:
        e_abs = np.hypot(ex, ey)
        psi_e = res["hmin_shell_deg"]
        hmin, psi_min = bore.hmin(e_abs, np.radians(psi_e))
        res["hmin"] = hmin
        res["hmin_shell_deg"] = np.degrees(psi_min) % 360.0
        stats_worn = {"wear_depth": depth.copy(), "e_shell_deg": psi_e}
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
        **stats_worn,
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


def _check_wear_depth(wear_depth, clearance):
    """The validated shell profile [m], or None for the round bore (None or all zeros)."""
    if wear_depth is None:
        return None
    d = np.asarray(wear_depth, dtype=float)
    if d.ndim != 1 or d.size < 8:
        raise ValueError(
            f"wear_depth must be a 1-D array of n_shell >= 8 depths over the shell angle "
            f"0-360 deg [m], got shape {d.shape}"
        )
    if not np.all(np.isfinite(d)):
        raise ValueError("wear_depth must be finite [m]; it holds NaN or inf")
    lo, hi = float(d.min()), float(d.max())
    dmax = WEAR_DEPTH_MAX_C * clearance
    if lo < 0.0 or hi > dmax:
        raise ValueError(
            f"wear_depth must lie in [0, {WEAR_DEPTH_MAX_C:g} c] = [0, {dmax * 1e6:.6g}] um "
            f"(c = bearing clearance {clearance * 1e6:.6g} um), got "
            f"[{lo * 1e6:.6g}, {hi * 1e6:.6g}] um"
        )
    if hi == 0.0:
        return None
    return d
