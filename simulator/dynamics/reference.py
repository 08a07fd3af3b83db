"""Reference solution of the coupled model with ``scipy.integrate.solve_ivp``.

The same equations as :func:`simulator.dynamics.coupled.coupled_accel`, in the time domain
with the crank angle as a state, integrated by SciPy's Radau IIA (order 5) at a tight
tolerance. It is the yardstick for the compiled RODAS3 integrator: tests call it with
the compiled right-hand side; the benchmark runs it twice: in a subprocess with
``NUMBA_DISABLE_JIT=1`` so that the right-hand side is plain Python/numpy, as the
issue's reference asks (``python -m simulator.dynamics.reference --json FILE``), and
in-process with the compiled right-hand side and the analytic Jacobian
(``analytic_jacobian=True``: the best a SciPy user could do with this model).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from simulator.dynamics.coupled import (
    _coupled_jac,
    _film_linearization,
    _journal_kin,
    _rhs_ctx,
    coupled_accel,
)
from simulator.engine.combustion import calibrate_pressure
from simulator.engine.crank import tdc_cos_sin, theta_context_d
from simulator.params import OperatingPoint, SimulationParams, get_preset

__all__ = ["reference_cycle", "time_domain_functions"]


def time_domain_functions(P, table):
    """Right-hand side and analytic Jacobian of the coupled model in the time domain.

    The state is ``Y = (theta, theta_dot, ex, ey, ex_dot, ey_dot, z)``. The right-hand
    side is the plain :func:`~simulator.dynamics.coupled.coupled_accel`; the Jacobian maps
    the crank-angle one of the compiled integrator (``f = dy/dtheta``,
    :func:`~simulator.dynamics.coupled._coupled_jac` with its theta column) to
    ``dY/dt``: ``d theta/dt = theta_dot`` and ``dy/dt = theta_dot f``, so
    ``d(dy/dt)/dy = theta_dot df/dy + f e_(theta_dot)^T`` and
    ``d(dy/dt)/dtheta = theta_dot df/dtheta``.

    Returns
    -------
    rhs, jac : callable
        ``rhs(t, Y) -> (7,)`` [SI per s] and ``jac(t, Y) -> (7, 7)``, as
        :func:`scipy.integrate.solve_ivp` takes them.
    """
    buf = np.empty(7)
    cs = tdc_cos_sin(P)
    yt = np.zeros(7)
    f0 = np.empty(7)
    fth = np.empty(7)
    lin = np.empty(14)
    Jm = np.zeros((7, 7))

    def rhs(t, y):
        coupled_accel(y[0], y[1:], P, table, buf)
        return np.array([y[1], buf[0], buf[1], buf[2], buf[3], buf[4], buf[5]])

    def jac(t, y):
        yt[:6] = y[1:]
        yt[6] = t
        ctx, dctx = theta_context_d(y[0], P, table, cs)
        _rhs_ctx(ctx, yt, P, f0)
        _, _, vsx, vsy = _journal_kin(ctx, yt, P)
        _film_linearization(yt, vsx, vsy, P, lin)
        _coupled_jac(ctx, dctx, yt, P, lin, f0, Jm, fth)
        w = y[1]
        J = np.zeros((7, 7))
        J[0, 1] = 1.0
        J[1:, 0] = w * fth[:6]
        J[1:, 1:] = w * Jm[:6, :6]
        J[1:, 1] += f0[:6]
        return J

    return rhs, jac


def reference_cycle(
    op: OperatingPoint,
    params: SimulationParams,
    theta0: float,
    y_start: np.ndarray,
    *,
    rtol: float = 1e-8,
    atol_e: float = 1e-12,
    n_dense: int = 20000,
    analytic_jacobian: bool = False,
):
    """Integrate one 720 deg cycle from a given coupled state.

    Parameters
    ----------
    op, params : OperatingPoint, SimulationParams
        As for :func:`simulator.dynamics.cycle.simulate` (dynamics must be ``coupled``).
    theta0 : float
        Crank angle at the start [rad].
    y_start : ndarray (7,)
        Coupled state ``[theta_dot, ex, ey, ex_dot, ey_dot, z, t]`` at ``theta0``.
    rtol, atol_e : float
        Radau tolerances (relative; absolute on eccentricity [m]).
    n_dense : int
        Dense-output samples (besides every step) searched for the minimum film.
    analytic_jacobian : bool
        Hand Radau the analytic Jacobian of the coupled right-hand side
        (:func:`simulator.dynamics.coupled._coupled_jac`, mapped to the time domain)
        instead of letting it difference the right-hand side.

    Returns
    -------
    dict
        ``hmin_um``, ``hmin_crank_deg`` (from ``theta0``), ``steps``, ``nfev``,
        ``njev``, ``wall_s`` (the integration alone: the right-hand side and Jacobian
        are called once before the clock starts, so JIT compilation is not timed),
        ``y_end`` (state at theta0 + 4 pi).
    """
    from simulator.dynamics.param_vector import parameter_vector

    pres = calibrate_pressure(op, params.engine, params.combustion, params.friction)
    table = np.ascontiguousarray(pres.p)
    P = parameter_vector(params, op)
    c = params.bearing.clearance
    rhs, jac = time_domain_functions(P, table)

    def end(t, y):
        return y[0] - (theta0 + 4.0 * math.pi)

    end.terminal = True
    end.direction = 1.0
    y0 = np.concatenate(([theta0], np.asarray(y_start, float)[:6]))
    w = op.omega
    atol = np.array([1e-9, 1e-6 * w, atol_e, atol_e, atol_e * w, atol_e * w, 1e-9])
    t_cycle = 4.0 * math.pi / w
    rhs(0.0, y0)  # compile (or load) the kernels before the clock starts
    if analytic_jacobian:
        jac(0.0, y0)
    t0 = time.perf_counter()
    sol = solve_ivp(
        rhs,
        (0.0, 2.0 * t_cycle),
        y0,
        method="Radau",
        rtol=rtol,
        atol=atol,
        events=end,
        dense_output=True,
        jac=jac if analytic_jacobian else None,
    )
    wall = time.perf_counter() - t0
    if sol.status != 1:
        raise RuntimeError(f"reference integration did not reach the cycle end: {sol.message}")
    te = float(sol.t_events[0][0])
    tt = np.unique(np.concatenate((sol.t[sol.t <= te], np.linspace(0.0, te, n_dense))))
    Y = sol.sol(tt)
    h = c - np.hypot(Y[2], Y[3])
    i = int(np.argmin(h))
    return {
        "hmin_um": float(h[i] * 1e6),
        "hmin_crank_deg": float(math.degrees(Y[0, i] - theta0)),
        "steps": int(sol.t.size - 1),
        "nfev": int(sol.nfev),
        "njev": int(sol.njev),
        "wall_s": wall,
        "y_end": sol.y_events[0][0][1:].tolist() + [te],
    }


def _main(argv=None):
    ap = argparse.ArgumentParser(description="Radau reference cycle of the coupled model")
    ap.add_argument("--speed-rpm", type=float, default=3000.0)
    ap.add_argument("--load-nm", type=float, default=110.0)
    ap.add_argument("--clearance-um", type=float, default=400.0)
    ap.add_argument("--preset", default="default")
    ap.add_argument("--force-model", default=None)
    ap.add_argument("--state", required=True, help="JSON list: theta0 then the 7 states")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--json", required=True)
    a = ap.parse_args(argv)
    ch = {"bearing__clearance": a.clearance_um * 1e-6, "options__dynamics": "coupled"}
    if a.force_model:
        ch["options__force_model"] = a.force_model
    params = get_preset(a.preset, **ch)
    st = json.loads(a.state)
    out = reference_cycle(
        OperatingPoint(a.speed_rpm, a.load_nm), params, st[0], np.array(st[1:]), rtol=a.rtol
    )
    import os

    out["numba_disabled"] = os.environ.get("NUMBA_DISABLE_JIT", "0") == "1"
    from simulator.io import write_json

    write_json(a.json, out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main())
