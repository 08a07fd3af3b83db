"""Archard wear with the paper's 1 um rule or Greenwood-Tripp mixed lubrication.

Two wear laws (``WearParams.mode``):

``paper``
    Seed eq 28, ``W_r = K F U / H`` [m^3/s] at every instant the minimum film is below
    ``h_limit`` (1 um), zero otherwise, with F the bearing force and U the sliding speed.
    The printed constants (k = 7e-3 mm^3/(N m) *and* division by H = 186 HV) count the
    hardness twice; we read 7e-3 as the dimensionless Archard K and H in pascals
    (186 HV = 1.824 GPa), which is the one dimensionally consistent reading.

``mixed``
    Greenwood & Tripp (1970) asperity pressure (:mod:`simulator.bearing.contact`)
    around the shell, sharing the load with the film (``asperity_in_loop``), and the
    local Archard depth rate ``d delta/dt = (K/H) p_a U_s`` with
    ``U_s = R |theta_dot - phi_dot|``, accumulated in the shell (rod) frame. Integrated
    over the shell it gives the volume rate ``(K/H) W_a U_s`` from the asperity load
    W_a, not from the total force.

Clearance growth over service hours: :class:`BearingWearState` and :func:`advance_wear`.

References
----------
Archard, J. F. (1953). J. Appl. Phys. 24:981. doi:10.1063/1.1721448
Greenwood, J. A. & Tripp, J. H. (1970). Proc. IMechE 185:625. doi:10.1243/PIME_PROC_1970_185_069_02
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from simulator._validation import check_range
from simulator.bearing.contact import (
    _GL_W,
    _GL_X,
    GT_LAMBDA_MAX,
    GT_LOG_TABLE,
    asperity_load,
    asperity_pressure,
)
from simulator.params import SimulationParams

__all__ = [
    "CycleWear",
    "cycle_wear",
    "mixed_wear_rate",
    "BearingWearState",
    "advance_wear",
]


@dataclass(frozen=True)
class CycleWear:
    """Wear over one simulated cycle.

    Attributes
    ----------
    crank_deg : ndarray
        Crank angle [deg].
    rate_paper : ndarray
        Eq 28 instantaneous wear rate [m^3/s] (zero where h_min >= h_limit).
    rate_mixed : ndarray
        Mixed-lubrication instantaneous volume rate (K/H) W_a U_s [m^3/s].
    asperity_load : ndarray
        W_a, asperity load [N].
    shell_deg : ndarray
        Shell angle grid in the rod frame [deg].
    depth_rate_map : ndarray (n_crank, n_shell)
        Local depth rate (K/H) p_a U_s [m/s].
    mean_rate_paper, mean_rate_mixed : float
        Time means over the cycle [m^3/s].
    mean_depth_rate : ndarray (n_shell,)
        Time-mean depth rate around the shell [m/s].
    """

    crank_deg: np.ndarray
    rate_paper: np.ndarray
    rate_mixed: np.ndarray
    asperity_load: np.ndarray
    shell_deg: np.ndarray
    depth_rate_map: np.ndarray
    mean_rate_paper: float
    mean_rate_mixed: float
    mean_depth_rate: np.ndarray
    hmin_profile: np.ndarray

    @property
    def mean_rate_paper_mm3_s(self) -> float:
        return self.mean_rate_paper * 1e9

    @property
    def mean_rate_mixed_mm3_s(self) -> float:
        return self.mean_rate_mixed * 1e9

    def mean_rate(self, mode: str) -> float:
        """Cycle-mean volume rate of the chosen law [m^3/s]."""
        return self.mean_rate_paper if mode == "paper" else self.mean_rate_mixed


@njit(cache=True)
def _mixed_rate_series(e, us, c, R, L, sigma, pscale, k_h, log_table, glx, glw):
    out = np.zeros(e.shape[0])
    for i in range(e.shape[0]):
        if c - e[i] < GT_LAMBDA_MAX * sigma:
            out[i] = k_h * us[i] * asperity_load(e[i], c, R, L, sigma, pscale, log_table, glx, glw)
    return out


def mixed_wear_rate(result) -> float:
    """Cycle-mean volume wear rate of the mixed law for a round bore [m^3/s].

    ``(K/H) <U_s W_a>`` with ``W_a`` from :func:`asperity_load` at each output instant
    (time mean by the trapezoid rule). The same quantity as
    :attr:`CycleWear.mean_rate_mixed`, without the shell map: the quadrature follows the
    contact arc, which at large clearance is only a few degrees wide (a 2-degree shell
    grid puts about five points across it), so this is the more accurate of the two
    and costs well under a millisecond. The environment and its surrogate table use it.
    """
    p: SimulationParams = result.params
    sf, bp = p.surface, p.bearing
    k_h = sf.wear_coefficient / sf.hardness_pa
    e = np.ascontiguousarray(result.eccentricity * bp.clearance, dtype=float)
    us = np.ascontiguousarray(
        bp.radius * np.abs(result.crank_speed - result.rod_speed), dtype=float
    )
    rate = _mixed_rate_series(
        e,
        us,
        bp.clearance,
        bp.radius,
        bp.length,
        sf.roughness,
        sf.gt_constant * sf.e_star,
        k_h,
        GT_LOG_TABLE,
        _GL_X,
        _GL_W,
    )
    return _time_mean(result.time_s, rate)


def _time_mean(t, x):
    return float(np.trapezoid(x, t) / (t[-1] - t[0]))


def cycle_wear(result, wear_depth=None, n_shell: int = 360) -> CycleWear:
    """Wear rates of a simulated cycle under both laws.

    Parameters
    ----------
    result : CycleResult
        Simulated cycle (its params give the bearing, surface and wear settings).
    wear_depth : ndarray (n_shell,), optional
        Worn depth of the shell against shell angle [m]; the film used for the asperity
        pressure is ``h = c0 + delta(psi) - e cos(psi - psi_e)`` (``psi_e`` the shell
        angle of the eccentricity) with c0 the unworn clearance
        (``result.params.bearing.clearance`` minus the mean depth: the cycle was run on
        the equivalent round bore). A cycle run on the worn bore itself
        (:func:`~simulator.dynamics.reynolds_cycle.simulate_reynolds` with
        ``wear_depth``) carries its profile, which is used (c0 is then its unworn
        clearance); passing a different ``wear_depth`` with it raises.
    n_shell : int
        Shell-angle grid size.
    """
    p: SimulationParams = result.params
    sf, wp, bp = p.surface, p.wear, p.bearing
    k_h = sf.wear_coefficient / sf.hardness_pa  # [1/Pa] = [m^2/N]
    t = result.time_s
    # eq 28 with the 1 um rule; F is the film force on the journal (equal and opposite
    # on the shell), U the sliding speed of eq 25
    below = result.hmin < wp.h_limit
    rate_paper = np.where(below, k_h * result.force * result.sliding_velocity, 0.0)
    # mixed: local asperity pressure on the shell
    psi = np.linspace(0.0, 360.0, n_shell, endpoint=False)
    e = result.eccentricity * bp.clearance
    psi_e = result.hmin_shell_deg  # the direction of e, on a round bore
    carried = result.stats.get("wear_depth") if isinstance(result.stats, dict) else None
    if carried is not None:
        if wear_depth is not None and not np.array_equal(np.asarray(wear_depth), carried):
            raise ValueError(
                "wear_depth: this cycle was simulated on a worn bore and carries its "
                "profile; pass wear_depth=None (or that same profile)"
            )
        if carried.shape != (n_shell,):
            raise ValueError(
                f"n_shell={n_shell} must match the cycle's worn profile ({carried.size})"
            )
        wear_depth = carried
        psi_e = result.stats["e_shell_deg"]
    if wear_depth is None:
        delta = np.zeros(n_shell)
        c0 = bp.clearance
    elif carried is not None:
        delta = np.asarray(wear_depth, dtype=float)
        c0 = bp.clearance
    else:
        delta = np.asarray(wear_depth, dtype=float)
        if delta.shape != (n_shell,):
            raise ValueError(f"wear_depth must have shape ({n_shell},), got {delta.shape}")
        c0 = bp.clearance - float(delta.mean())
    us = bp.radius * np.abs(result.crank_speed - result.rod_speed)
    dpsi = 2 * math.pi / n_shell
    # only instants whose thinnest film is within GT_LAMBDA_MAX sigma carry asperities
    active = (c0 + delta.min() - e) < GT_LAMBDA_MAX * sf.roughness
    pa = np.zeros((e.size, n_shell))
    hmin_profile = c0 - e if wear_depth is None else None  # round bore: exact
    if hmin_profile is None or np.any(active):
        rows = slice(None) if hmin_profile is None else active
        h = (
            c0
            + delta[None, :]
            - e[rows, None] * np.cos(np.radians(psi[None, :] - psi_e[rows, None]))
        )
        if hmin_profile is None:
            hmin_profile = h.min(axis=1)
            pa = asperity_pressure(h, sf)
            pa[~active] = 0.0
        else:
            pa[active] = asperity_pressure(h, sf)
    wa = pa.sum(axis=1) * bp.radius * bp.length * dpsi  # scalar load magnitude (sum |p| dA)
    depth = k_h * pa * us[:, None]
    rate_mixed = depth.sum(axis=1) * bp.radius * bp.length * dpsi
    mean_depth = np.trapezoid(depth, t, axis=0) / (t[-1] - t[0])
    return CycleWear(
        crank_deg=result.crank_deg,
        rate_paper=rate_paper,
        rate_mixed=rate_mixed,
        asperity_load=wa,
        shell_deg=psi,
        depth_rate_map=depth,
        mean_rate_paper=_time_mean(t, rate_paper),
        mean_rate_mixed=_time_mean(t, rate_mixed),
        mean_depth_rate=mean_depth,
        hmin_profile=hmin_profile,
    )


@dataclass(frozen=True)
class BearingWearState:
    """Accumulated wear of one bearing (the degradation state the env steps).

    Attributes
    ----------
    clearance0 : float
        Unworn radial clearance [m].
    wear_depth : ndarray (n_shell,)
        Worn depth against shell angle [m] (profile growth).
    wear_volume : float
        Accumulated wear volume [m^3].
    growth : str
        ``"uniform"`` (the paper's assumption: the volume spread evenly over the shell,
        ``dc = V / (2 pi R L)``) or ``"profile"`` (the local depth map deepens).
    """

    clearance0: float
    wear_depth: np.ndarray = field(default_factory=lambda: np.zeros(360))
    wear_volume: float = 0.0
    growth: str = "uniform"

    def __post_init__(self):
        check_range("clearance0", self.clearance0, 1e-6, 5e-3, unit="m")
        if self.growth not in ("uniform", "profile"):
            raise ValueError(f"growth={self.growth!r} must be 'uniform' or 'profile'")
        d = np.asarray(self.wear_depth, dtype=float)
        if d.ndim != 1 or not np.all(np.isfinite(d)) or np.any(d < 0):
            raise ValueError("wear_depth must be a finite non-negative 1-D array [m]")
        object.__setattr__(self, "wear_depth", d)

    def clearance(self, radius: float, length: float) -> float:
        """Equivalent round-bore clearance c0 + mean depth [m] (what the closed-form
        film models see; the FD Reynolds solver can take the profile itself)."""
        if self.growth == "uniform":
            return self.clearance0 + self.wear_volume / (2 * math.pi * radius * length)
        return self.clearance0 + float(self.wear_depth.mean())


def advance_wear(
    state: BearingWearState,
    wear: CycleWear,
    mode: str,
    duration_s: float,
    radius: float,
    length: float,
) -> BearingWearState:
    """Advance the wear state by ``duration_s`` seconds at one operating point.

    The cycle-mean volume rate of ``mode`` times the duration is added to the wear
    volume. With ``growth="uniform"`` the clearance grows by V/(2 pi R L); with
    ``"profile"`` the depth map grows by the time-mean local depth rate (mixed mode) or,
    for the paper's law, which has no location, by the volume spread evenly.
    Volume is conserved either way: the added depth integrates to the added volume.
    """
    check_range("duration_s", duration_s, 0.0, 1e12, unit="s")
    dv = wear.mean_rate(mode) * duration_s
    depth = state.wear_depth
    if state.growth == "profile":
        n = depth.size
        if mode == "mixed" and wear.mean_depth_rate.size == n and wear.mean_rate_mixed > 0:
            add = wear.mean_depth_rate * duration_s
        else:
            add = np.full(n, dv / (2 * math.pi * radius * length))
        depth = depth + add
        # volume from the depth map itself keeps the two exactly consistent
        dv = float(add.sum() * (2 * math.pi / n) * radius * length)
    return replace(state, wear_depth=depth, wear_volume=state.wear_volume + dv)
