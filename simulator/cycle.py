"""One engine cycle at an operating point: the simulator's main entry point.

:func:`simulate` calibrates the cylinder pressure to the requested brake torque, sets the
initial crank speed so that the cycle-mean speed equals the set-point, integrates the
chosen dynamics through the warm-up cycles and returns a :class:`CycleResult` over the
last 720 deg cycle against the monitored cylinder's crank angle.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ._validation import check_range
from .combustion import CylinderPressure, calibrate_pressure, friction_torque
from .dynamics import (
    N_P,
    PI,
    gas_pressure_array,
    integrate_coupled,
    journal_film_array,
    mobility_orbit,
    rigid_engine_cycle,
    rigid_engine_cycle_grid,
    rigid_grid,
    rigid_speed_grid,
)
from .films import MODEL_IDS
from .params import OperatingPoint, SimulationParams, default_preset
from .wear import gt_vector

__all__ = ["CycleResult", "simulate", "parameter_vector", "SimulationError"]

P_ATM = 101325.0  # crankcase pressure [Pa]


class SimulationError(RuntimeError):
    """The integrator could not complete the cycle (step limit or underflow)."""


def parameter_vector(params: SimulationParams, op: OperatingPoint) -> np.ndarray:
    """Pack parameters into the flat vector the compiled kernels read.

    Layout: :data:`simulator.dynamics.P_NAMES`, then the asperity-contact vector of
    :func:`simulator.wear.gt_vector`.
    """
    e, bp, fr, ct, co = (
        params.engine,
        params.bearing,
        params.friction,
        params.control,
        params.contact,
    )
    P = np.zeros(N_P)
    P[PI["R"]] = e.crank_radius
    P[PI["b"]] = e.rod_length
    P[PI["beta"]] = e.rod_com / e.rod_length
    P[PI["m_p"]] = e.piston_mass
    P[PI["m_b"]] = e.rod_mass
    P[PI["I_b"]] = e.rod_inertia
    P[PI["I_c"]] = e.crank_inertia
    P[PI["A_piston"]] = e.piston_area
    P[PI["Rb"]] = bp.radius
    P[PI["Lb"]] = bp.length
    P[PI["c"]] = bp.clearance
    P[PI["mu"]] = bp.viscosity
    fm = params.options.force_model
    P[PI["model_id"]] = MODEL_IDS[fm] if fm in MODEL_IDS else -1
    P[PI["film_scale"]] = 0.5 if params.options.half_factor else 1.0
    P[PI["omega_set"]] = op.omega
    P[PI["T_set"]] = op.load_nm
    P[PI["kp"]] = ct.kp
    P[PI["ki"]] = ct.ki
    P[PI["fr_c0"]] = fr.c0
    P[PI["fr_c1"]] = fr.c1
    P[PI["fr_c2"]] = fr.c2
    P[PI["Vd_cm3"]] = e.displacement * 1e6
    P[PI["h_contact"]] = co.h_contact
    P[PI["k_contact"]] = co.stiffness
    P[PI["d_contact"]] = co.damping
    tdc = e.cylinder_tdc_deg()
    for k in range(4):
        P[PI["tdc0"] + k] = math.radians(tdc[k])
    P[PI["k_mon"]] = e.monitored_cylinder - 1
    P[PI["p_crankcase"]] = P_ATM
    return np.concatenate((P, gt_vector(params)))


@dataclass(frozen=True)
class CycleResult:
    """Response over one 720 deg cycle, sampled uniformly in crank angle.

    Arrays (length ``n``) are against ``crank_deg``, the monitored cylinder's crank angle
    from its firing TDC [deg]. Forces are those of the film on the crank pin (journal)
    in the engine frame (X horizontal, Y along the cylinder towards the head); the rod's
    big end feels the opposite.

    Attributes
    ----------
    crank_deg, time_s : ndarray
        Crank angle [deg] and time from the start of the cycle [s].
    fx, fy, force : ndarray
        Film force components and magnitude [N].
    ex, ey : ndarray
        Journal centre relative to the sleeve centre [m].
    eccentricity : ndarray
        Eccentricity ratio e/c [-].
    attitude_deg : ndarray
        Direction of e in the engine frame, counter-clockwise from +X [deg].
    hmin : ndarray
        Minimum film thickness c - e [m].
    hmin_shell_deg : ndarray
        Shell angle of the minimum film in the rod frame, counter-clockwise from the rod
        axis pointing at the piston pin [deg].
    sliding_velocity : ndarray
        U, relative tangential surface speed at the minimum film [m/s] (eq 25 corrected).
    normal_velocity : ndarray
        V = c d(eps)/dt, approach speed of the surfaces at the minimum film [m/s] (eq 26).
    crank_speed : ndarray
        Crank speed [rad/s].
    rod_speed : ndarray
        Rod angular velocity phi_dot (clockwise positive) [rad/s].
    brake_torque, friction_torque, gas_pressure : ndarray
        Dynamometer torque [N m], eq 7 torque [N m], monitored cylinder pressure [Pa].
    """

    crank_deg: np.ndarray
    time_s: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    force: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    dex: np.ndarray
    dey: np.ndarray
    eccentricity: np.ndarray
    attitude_deg: np.ndarray
    hmin: np.ndarray
    hmin_shell_deg: np.ndarray
    sliding_velocity: np.ndarray
    normal_velocity: np.ndarray
    crank_speed: np.ndarray
    rod_speed: np.ndarray
    brake_torque: np.ndarray
    friction_torque: np.ndarray
    gas_pressure: np.ndarray
    op: OperatingPoint
    params: SimulationParams
    pressure: CylinderPressure
    h_min_fine: float
    h_min_fine_deg: float
    state_start: np.ndarray = None
    state_end: np.ndarray = None
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def hmin_um(self) -> float:
        """Minimum film thickness over the cycle [um] (over every integrator step)."""
        return 1e6 * min(float(self.hmin.min()), self.h_min_fine)

    @property
    def hmin_crank_deg(self) -> float:
        """Crank angle of the minimum film thickness [deg]."""
        i = int(np.argmin(self.hmin))
        if self.h_min_fine < self.hmin[i]:
            return float(self.h_min_fine_deg)
        return float(self.crank_deg[i])

    @property
    def mean_speed_rpm(self) -> float:
        """Cycle-mean crank speed, 720 deg over the cycle duration [rpm]."""
        dur = self.time_s[-1] - self.time_s[0]
        span = math.radians(self.crank_deg[-1] - self.crank_deg[0])
        return span / dur * 30.0 / math.pi

    @property
    def mean_brake_torque(self) -> float:
        """Time-mean dynamometer torque [N m]."""
        return float(_time_mean(self.time_s, self.brake_torque))

    def state_at(self, crank_deg: float) -> np.ndarray:
        """``[theta_dot, ex, ey, ex_dot, ey_dot]`` at an output sample of the cycle (a warm
        start for :func:`simulate` with ``lead_deg = 720 - crank_deg``)."""
        k = int(round(float(crank_deg) / (720.0 / (self.crank_deg.size - 1))))
        if not 0 <= k < self.crank_deg.size or abs(self.crank_deg[k] - crank_deg) > 1e-6:
            raise ValueError(f"crank_deg={crank_deg!r} is not an output sample of this cycle")
        return np.array([self.crank_speed[k], self.ex[k], self.ey[k], self.dex[k], self.dey[k]])

    def film_thickness(self, n_shell: int = 360):
        """Film thickness around the shell against crank angle.

        Returns
        -------
        shell_deg : ndarray (n_shell,)
            Shell angle in the rod frame [deg].
        h : ndarray (n, n_shell)
            Film thickness [m] (round bore: ``c - e cos(psi - psi_min)``).
        """
        psi = np.linspace(0.0, 360.0, n_shell, endpoint=False)
        e = self.eccentricity * self.params.bearing.clearance
        h = self.params.bearing.clearance - e[:, None] * np.cos(
            np.radians(psi[None, :] - self.hmin_shell_deg[:, None])
        )
        return psi, h

    def summary(self) -> dict:
        """Scalar results (the CLI's JSON)."""
        return {
            "speed_rpm": self.op.speed_rpm,
            "load_nm": self.op.load_nm,
            "clearance_um": self.params.bearing.clearance * 1e6,
            "force_model": self.params.options.force_model,
            "dynamics": self.params.options.dynamics,
            "preset": self.params.name,
            "hmin_um": self.hmin_um,
            "hmin_crank_deg": self.hmin_crank_deg,
            "hmin_shell_deg": float(self.hmin_shell_deg[int(np.argmin(self.hmin))]),
            "max_eccentricity": float(self.eccentricity.max()),
            "force_max_N": float(self.force.max()),
            "force_max_crank_deg": float(self.crank_deg[int(np.argmax(self.force))]),
            "U_max_m_s": float(self.sliding_velocity.max()),
            "V_max_m_s": float(np.abs(self.normal_velocity).max()),
            "mean_speed_rpm": self.mean_speed_rpm,
            "mean_brake_torque_Nm": self.mean_brake_torque,
            "peak_pressure_bar": self.pressure.peak / 1e5,
            "fuel_mg_per_cycle": self.pressure.fuel_mass * 1e6,
            "steps": self.stats.get("steps", 0),
            "wall_s": self.wall_s,
        }

    def to_dataframe(self):
        """Per-sample results as a pandas DataFrame with unit-suffixed columns."""
        import pandas as pd

        return pd.DataFrame(
            {
                "crank_deg": self.crank_deg,
                "time_s": self.time_s,
                "fx_N": self.fx,
                "fy_N": self.fy,
                "force_N": self.force,
                "eccentricity": self.eccentricity,
                "attitude_deg": self.attitude_deg,
                "hmin_um": self.hmin * 1e6,
                "hmin_shell_deg": self.hmin_shell_deg,
                "U_m_s": self.sliding_velocity,
                "V_m_s": self.normal_velocity,
                "crank_speed_rpm": self.crank_speed * 30.0 / math.pi,
                "rod_speed_rad_s": self.rod_speed,
                "brake_torque_Nm": self.brake_torque,
                "friction_torque_Nm": self.friction_torque,
                "gas_pressure_bar": self.gas_pressure / 1e5,
            }
        )


def _time_mean(t, x):
    return np.trapezoid(x, t) / (t[-1] - t[0])


def _initial_speed(P, table, omega, points=360, grid=None):
    """Crank speed at theta = 0 that makes the rigid engine's cycle-mean speed omega.

    The mean over a cycle shifts one-for-one with the initial speed (to first order), so
    one correction brings it within 1e-5 of the set-point; a second makes sure.
    ``grid`` is the :func:`~simulator.dynamics.rigid_grid` of ``points`` steps from 0
    (built here when omitted: the theta-only terms are evaluated once for all passes).
    """
    h = 4.0 * math.pi / points
    G = rigid_grid(0.0, h, points, P, table) if grid is None else grid
    w0 = omega
    for _ in range(3):
        _, _, t = rigid_speed_grid(w0, 0.0, h, points, G, P)
        wmean = 4.0 * math.pi / t
        w0 += omega - wmean
        if abs(omega - wmean) < 1e-6 * omega:
            break
    return w0


def simulate(
    op: OperatingPoint | None = None,
    params: SimulationParams | None = None,
    *,
    speed_rpm: float | None = None,
    load_nm: float | None = None,
    cycles: int | None = None,
    initial_state: np.ndarray | None = None,
    lead_deg: float = 0.0,
) -> CycleResult:
    """Simulate the engine to a periodic cycle and return the last one.

    Parameters
    ----------
    op : OperatingPoint, optional
        Speed and load set-point; alternatively pass ``speed_rpm`` and ``load_nm``.
    params : SimulationParams, optional
        Model parameters; :func:`~simulator.params.default_preset` if omitted.
    cycles : int, optional
        Total cycles to integrate (warm-up plus the reported one); default
        ``params.solver.warmup_cycles + 1``.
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

    Returns
    -------
    CycleResult
    """
    t0 = time.perf_counter()
    if op is None:
        if speed_rpm is None or load_nm is None:
            raise ValueError("give an OperatingPoint or both speed_rpm and load_nm")
        op = OperatingPoint(speed_rpm, load_nm)
    params = params or default_preset()
    sol = params.solver
    ncyc = sol.warmup_cycles + 1 if cycles is None else int(check_range("cycles", cycles, 1, 1000))
    fm = params.options.force_model
    if fm == "reynolds":
        from .reynolds_loop import simulate_reynolds

        return simulate_reynolds(op, params, ncyc, initial_state=initial_state)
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
            theta0, y0, theta_out, P, table, atol, sol.rtol, 1e-4, sol.max_steps, sol.dense_output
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
    return CycleResult(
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


def _derive(theta, w, ex, ey, dex, dey, z, t, P, table, params, rigid, forces=None):
    """Derived per-sample quantities; ``rigid`` holds (fx, fy, phi_dot) for mobility,
    ``forces`` (fx, fy) the coupled integrator's force at the samples (else evaluated)."""
    n = theta.shape[0]
    R, b, c, Rb = P[PI["R"]], P[PI["b"]], P[PI["c"]], P[PI["Rb"]]
    gp = gas_pressure_array(theta, table)
    if rigid is not None:
        fx, fy, phid = rigid
    else:
        fx = np.empty(n)
        fy = np.empty(n)
        xb = R * np.sin(theta) - ex
        vxb = R * np.cos(theta) * w - dex
        phid = -vxb / np.sqrt(b * b - xb * xb)
        if forces is not None:
            fx, fy = forces
        else:
            journal_film_array(ex, ey, dex, dey, -w, -phid, P, fx, fy)
    e = np.hypot(ex, ey)
    nx = np.where(e > 0, ex / np.where(e > 0, e, 1), 1.0)
    ny = np.where(e > 0, ey / np.where(e > 0, e, 1), 0.0)
    # rates in the engine frame
    edot_n = dex * nx + dey * ny  # d|e|/dt
    edot_t = -dex * ny + dey * nx  # e * gamma_dot (ccw)
    omega_j = -w
    omega_b = -phid
    U = np.abs(Rb * (omega_j - omega_b) + edot_t)
    # rod axis towards the piston pin: -(sin phi, cos phi); shell angle ccw from it
    phi = np.pi - np.arcsin(np.clip((R * np.sin(theta) - ex) / b, -1, 1))
    ax_, ay_ = -np.sin(phi), -np.cos(phi)
    psi = np.degrees(np.arctan2(ax_ * ny - ay_ * nx, ax_ * nx + ay_ * ny)) % 360.0
    crank_deg = np.degrees(theta - theta[0])
    return dict(
        crank_deg=crank_deg,
        time_s=t - t[0],
        fx=fx,
        fy=fy,
        force=np.hypot(fx, fy),
        ex=ex,
        ey=ey,
        dex=dex,
        dey=dey,
        eccentricity=e / c,
        attitude_deg=np.degrees(np.arctan2(ey, ex)),
        hmin=c - e,
        hmin_shell_deg=psi,
        sliding_velocity=U,
        normal_velocity=edot_n,
        crank_speed=w,
        rod_speed=phid,
        brake_torque=P[PI["T_set"]] + P[PI["kp"]] * (w - P[PI["omega_set"]]) + P[PI["ki"]] * z,
        friction_torque=friction_torque(w, params.friction, params.engine),
        gas_pressure=gp,
    )
