"""The response over one cycle (:class:`CycleResult`) and its derived quantities."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from simulator.dynamics.coupled import journal_film_array
from simulator.engine.combustion import CylinderPressure, friction_torque
from simulator.engine.crank import gas_pressure_array
from simulator.layout import PI
from simulator.params import OperatingPoint, SimulationParams

__all__ = [
    "CycleResult",
    "SimulationError",
]


class SimulationError(RuntimeError):
    """The integrator could not complete the cycle (step limit or underflow)."""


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
            Film thickness [m]: round bore ``c - e cos(psi - psi_min)``; a cycle run on
            a worn bore (``stats["wear_depth"]``, the FD driver) ``c + delta(psi) -
            e cos(psi - psi_e)`` with ``psi_e = stats["e_shell_deg"]``, the eccentricity's
            shell angle, and the profile interpolated linearly (periodic) onto ``psi``.
        """
        psi = np.linspace(0.0, 360.0, n_shell, endpoint=False)
        c = self.params.bearing.clearance
        e = self.eccentricity * c
        stats = self.stats if isinstance(self.stats, dict) else {}
        psi_e, delta = self.hmin_shell_deg, 0.0
        if stats.get("wear_depth") is not None:
            d = np.asarray(stats["wear_depth"], dtype=float)
            grid = np.linspace(0.0, 360.0, d.size, endpoint=False)
            delta = np.interp(psi, grid, d, period=360.0)[None, :]
            psi_e = np.asarray(stats["e_shell_deg"])
        h = c + delta - e[:, None] * np.cos(np.radians(psi[None, :] - psi_e[:, None]))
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
