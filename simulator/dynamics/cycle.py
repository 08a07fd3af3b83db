"""One engine cycle at an operating point: the simulator's main entry point.

:func:`simulate` calibrates the cylinder pressure to the requested brake torque, sets the
initial crank speed so that the cycle-mean speed equals the set-point, integrates the
chosen dynamics (``coupled``: :mod:`simulator.dynamics.coupled` with
:mod:`simulator.dynamics.rodas`; ``mobility``: :mod:`simulator.bearing.mobility` on the
rigid engine of :mod:`simulator.engine.rigid`) through the warm-up cycles and returns a
:class:`~simulator.dynamics.result.CycleResult` over the last 720 deg cycle against the
monitored cylinder's crank angle.
"""

from __future__ import annotations

import math
import time

import numpy as np

from simulator._validation import ValidationError, check_int, check_range
from simulator.bearing.mobility import mobility_orbit
from simulator.dynamics.param_vector import parameter_vector
from simulator.dynamics.result import CycleResult, SimulationError, _derive
from simulator.dynamics.rodas import integrate_coupled
from simulator.engine.combustion import calibrate_pressure
from simulator.engine.rigid import (
    _initial_speed,
    rigid_engine_cycle,
    rigid_engine_cycle_grid,
    rigid_grid,
)
from simulator.layout import N_P, PI
from simulator.params import OperatingPoint, SimulationParams, default_preset

__all__ = [
    "simulate",
    "SPEED_HOLD_TOL",
]

#: Largest relative departure of the cycle-mean crank speed from the set-point that
#: :func:`simulate` accepts [-]. At low speed and high load the dynamometer's PI trim
#: (:class:`~simulator.params.ControlParams`) cannot hold the set-point within the
#: warm-up (500 rpm / 170 N m settles 10 % low); such a point is refused by name rather
#: than reported under a set-point it did not run at (issue 12).
SPEED_HOLD_TOL = 0.01


def simulate(
    op: OperatingPoint | None = None,
    params: SimulationParams | None = None,
    *,
    speed_rpm: float | None = None,
    load_nm: float | None = None,
    cycles: int | None = None,
    initial_state: np.ndarray | None = None,
    lead_deg: float = 0.0,
    wear_depth: np.ndarray | None = None,
) -> CycleResult:
    """Simulate the engine to a periodic cycle and return the last one.

    Parameters
    ----------
    op : OperatingPoint, optional
        Speed and load set-point; alternatively pass ``speed_rpm`` and ``load_nm``.
    params : SimulationParams, optional
        Model parameters; :func:`~simulator.params.default_preset` if omitted.
    cycles : int, optional
        Total cycles to integrate (warm-up plus the reported one), 1-1000; default
        ``params.solver.warmup_cycles + 1``. The integrator's step budget is
        ``params.solver.max_steps`` per cycle.
    initial_state : ndarray, optional
        State ``[theta_dot, ex, ey, ex_dot, ey_dot]`` at theta = 0 to warm-start from
        (e.g. ``state_end`` of the previous environment step); the centred journal of
        seed Table II otherwise. Only the journal entries are used (coupled: ``ex, ey,
        ex_dot, ey_dot``; mobility: ``ex, ey``); the crank speed always starts from the
        value that makes the cycle-mean speed the set-point.
    lead_deg : float
        Start this many degrees before the first cycle, a multiple of 2 deg in [0, 720)
        (coupled dynamics only): ``initial_state`` is then the state at crank angle
        ``720 - lead_deg`` (e.g. :meth:`CycleResult.state_at` of the previous result), the
        crank speed and controller start from the rigid engine's periodic values there.
        A warm start at a new set-point settles within about 60 deg, so
        ``warmup_cycles = 0`` with a lead of 180 deg integrates 1.25 cycles where a
        warm-up cycle costs 2 (the environment's full fidelity).
    wear_depth : ndarray (n_shell,), optional
        A worn shell [m] over the shell angle (``force_model="reynolds"`` only: the FD
        film on the worn bore, :func:`~simulator.dynamics.reynolds_cycle.simulate_reynolds`;
        the closed forms and the finite table are round-bore models).

    Returns
    -------
    CycleResult

    Raises
    ------
    ValidationError
        A bad argument, a load the engine cannot make at that speed (intake pressure,
        :func:`~simulator.engine.combustion.calibrate_pressure`), or a set-point whose
        cycle-mean speed departs from it by more than :data:`SPEED_HOLD_TOL`.
    SimulationError
        The integrator failed (step limit, step underflow, non-finite state).
    """
    t0 = time.perf_counter()
    if op is None:
        if speed_rpm is None or load_nm is None:
            raise ValueError("give an OperatingPoint or both speed_rpm and load_nm")
        op = OperatingPoint(speed_rpm, load_nm)
    params = params or default_preset()
    sol = params.solver
    ncyc = sol.warmup_cycles + 1 if cycles is None else check_int("cycles", cycles, 1, 1000)
    fm = params.options.force_model
    if fm == "reynolds":
        from simulator.dynamics.reynolds_cycle import simulate_reynolds

        return simulate_reynolds(
            op, params, ncyc, initial_state=initial_state, wear_depth=wear_depth
        )
    if wear_depth is not None:
        raise ValueError(
            "wear_depth is taken only with force_model='reynolds' (the FD film on the worn "
            f"bore), got force_model={fm!r}: the closed forms and the finite table are "
            "round-bore models"
        )
    lead_deg = float(check_range("lead_deg", lead_deg, 0.0, 720.0, hi_open=True, unit="deg"))
    k_lead = int(round(lead_deg / 2.0))
    if abs(lead_deg - 2.0 * k_lead) > 1e-9:
        raise ValueError(f"lead_deg={lead_deg!r}: must be a multiple of 2 deg in [0, 720)")
    pres = calibrate_pressure(op, params.engine, params.combustion, params.friction)
    table = np.ascontiguousarray(pres.p)
    P = parameter_vector(params, op)
    mobility = params.options.dynamics == "mobility"
    npts = sol.mobility_points if mobility else sol.points_per_cycle
    if k_lead and mobility:
        raise ValueError("lead_deg applies to the coupled dynamics only")
    theta_end = 4.0 * math.pi * ncyc
    theta_out = np.linspace(theta_end - 4.0 * math.pi, theta_end, npts + 1)
    rgrid = rigid_grid(0.0, 4.0 * math.pi / 360, 360, P, table)
    w0 = _initial_speed(P, table, op.omega, 360, rgrid)
    theta0 = -math.radians(2.0 * k_lead)
    z0 = 0.0
    if k_lead:
        # the rigid engine's periodic crank speed and controller state at 720 - lead
        T0, _ = rigid_engine_cycle_grid(0.0, w0, 0.0, 360, P, table, rgrid)
        w0, z0 = float(T0[360 - k_lead, 1]), float(T0[360 - k_lead, 7])
    if not mobility:
        y0 = np.zeros(7)
        y0[0] = w0
        y0[5] = z0
        if initial_state is not None:
            # journal position and velocity only: the crank speed follows the new set-point
            y0[1:5] = np.asarray(initial_state, dtype=float)[1:5]
        atol = np.array(
            [
                1e-6 * op.omega,
                sol.atol_e,
                sol.atol_e,
                sol.atol_e * op.omega,
                sol.atol_e * op.omega,
                1e-6,
                1e-9,
            ]
        )
        Y, st, Fo = integrate_coupled(
            theta0,
            y0,
            theta_out,
            P,
            table,
            atol,
            sol.rtol,
            1e-4,
            # the budget is per cycle (SolverParams.max_steps), the lead counting as one
            sol.max_steps * (ncyc + (1 if k_lead else 0)),
            sol.dense_output,
        )
        status = int(st[5])
        if status != 0:
            raise SimulationError(
                f"coupled integration failed (status {status}: "
                f"{ {1: 'step limit', 2: 'step underflow', 3: 'non-finite'}.get(status) }) at "
                f"{op.speed_rpm} rpm / {op.load_nm} N m / c = {params.bearing.clearance * 1e6} um"
            )
        stats = {"steps": int(st[0]), "rejected": int(st[1]), "min_step_rad": float(st[2])}
        hfine = float(st[3])
        hfine_deg = math.degrees(float(st[4]) % (4 * math.pi))
        w = Y[:, 0]
        ex, ey, dex, dey = Y[:, 1], Y[:, 2], Y[:, 3], Y[:, 4]
        z, t = Y[:, 5], Y[:, 6]
        rigid = None
        forces = (Fo[:, 0].copy(), Fo[:, 1].copy())
        s0, s1 = Y[0].copy(), Y[-1].copy()
    else:
        if npts == 360:
            T, _ = rigid_engine_cycle_grid(0.0, w0, 0.0, npts, P, table, rgrid)
        else:
            T, _ = rigid_engine_cycle(0.0, w0, 0.0, npts, P, table)
        n = npts
        scale = P[PI["film_scale"]]
        wbar = 0.5 * (-T[:n, 1] - T[:n, 5])
        dtdk = (4.0 * math.pi / n) / T[:n, 1]
        e0 = np.zeros(2) if initial_state is None else np.asarray(initial_state, float)[1:3]
        sub = 1
        E = mobility_orbit(
            -T[:n, 3] / scale,
            -T[:n, 4] / scale,
            wbar,
            dtdk,
            int(P[PI["model_id"]]),
            P[PI["Rb"]],
            P[PI["Lb"]],
            P[PI["c"]],
            P[PI["mu"]],
            ncyc,
            e0[0],
            e0[1],
            sub,
            P[N_P:],
        )
        w, z, t = T[:, 1], T[:, 7], T[:, 6] + (ncyc - 1) * T[-1, 6]
        ex, ey = E[:, 0], E[:, 1]
        wb = np.concatenate((wbar, wbar[:1]))
        dex = E[:, 2] - wb * ey
        dey = E[:, 3] + wb * ex
        hfine = math.inf
        hfine_deg = 0.0
        stats = {"steps": int(ncyc * n * sub), "rejected": 0}
        rigid = (-T[:, 3], -T[:, 4], T[:, 5])
        forces = None
        s0 = np.array([w[0], ex[0], ey[0], dex[0], dey[0], z[0], t[0]])
        s1 = np.array([w[-1], ex[-1], ey[-1], dex[-1], dey[-1], z[-1], t[-1]])
    res = _derive(theta_out, w, ex, ey, dex, dey, z, t, P, table, params, rigid, forces)
    for name in ("fx", "fy", "hmin", "crank_speed"):
        arr = res[name]
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f"non-finite {name} in the simulated cycle")
    out = CycleResult(
        **res,
        op=op,
        params=params,
        pressure=pres,
        h_min_fine=hfine,
        h_min_fine_deg=hfine_deg,
        state_start=s0,
        state_end=s1,
        stats=stats,
        wall_s=time.perf_counter() - t0,
    )
    dev = out.mean_speed_rpm / op.speed_rpm - 1.0
    if abs(dev) > SPEED_HOLD_TOL:
        raise ValidationError(
            f"speed_rpm={op.speed_rpm:g} cannot be held at load_nm={op.load_nm:g}: the "
            f"cycle-mean speed is {out.mean_speed_rpm:.1f} rpm ({100 * dev:+.1f} %), beyond the "
            f"allowed {100 * SPEED_HOLD_TOL:g} % of the set-point; raise the speed or lower "
            "the load"
        )
    return out
