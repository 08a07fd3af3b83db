"""Archard wear with the paper's 1 um rule or Greenwood-Tripp mixed lubrication.

Two wear laws (``WearParams.mode``):

``paper``
    Seed eq 28, ``W_r = K F U / H`` [m^3/s] at every instant the minimum film is below
    ``h_limit`` (1 um), zero otherwise, with F the bearing force and U the sliding speed.
    The printed constants (k = 7e-3 mm^3/(N m) *and* division by H = 186 HV) count the
    hardness twice; we read 7e-3 as the dimensionless Archard K and H in pascals
    (186 HV = 1.824 GPa), which is the one dimensionally consistent reading.

``mixed``
    Greenwood & Tripp (1970) asperity pressure ``p_a = K_GT E* F_5/2(h/sigma)`` around the
    shell, sharing the load with the film (``asperity_in_loop``), and the local Archard
    depth rate ``d delta/dt = (K/H) p_a U_s`` with ``U_s = R |theta_dot - phi_dot|``,
    accumulated in the shell (rod) frame. Integrated over the shell it gives the volume
    rate ``(K/H) W_a U_s`` from the asperity load W_a, not from the total force.

``F_5/2`` is evaluated exactly through the parabolic cylinder function,
``F_n(l) = Gamma(n+1)/sqrt(2 pi) exp(-l^2/4) D_-(n+1)(l)``, tabulated for the compiled
kernels; the common power-law fit ``4.4086e-5 (4 - l)^6.804`` is available as
:func:`gt_f52_fit` (within 11 % for l <= 2, far off beyond 2.5: see the tests).

References
----------
Archard, J. F. (1953). J. Appl. Phys. 24:981. doi:10.1063/1.1721448
Greenwood, J. A. & Tripp, J. H. (1970). Proc. IMechE 185:625. doi:10.1243/PIME_PROC_1970_185_069_02
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.special as sps
from numba import njit

from ._validation import check_range
from .params import SimulationParams, SurfaceParams

__all__ = [
    "gt_f52",
    "gt_f52_fit",
    "GT_LAMBDA_MAX",
    "asperity_pressure",
    "asperity_force",
    "CycleWear",
    "cycle_wear",
    "mixed_wear_rate",
    "asperity_load",
    "BearingWearState",
    "advance_wear",
]

#: Beyond this film ratio h/sigma the asperity pressure is taken as zero
#: (F_5/2(6) / F_5/2(0) = 5e-11).
GT_LAMBDA_MAX = 6.0
_GT_N = 601
_GT_LAM = np.linspace(0.0, GT_LAMBDA_MAX, _GT_N)


def gt_f52(lam):
    """Exact Greenwood-Tripp integral F_5/2(lambda) [-] (parabolic cylinder form)."""
    lam = np.asarray(lam, dtype=float)
    d, _ = sps.pbdv(-3.5, lam)
    return sps.gamma(3.5) / math.sqrt(2 * math.pi) * np.exp(-lam * lam / 4.0) * d


def gt_f52_fit(lam):
    """The usual fit ``4.4086e-5 (4 - lambda)^6.804`` for lambda < 4, else 0 [-]."""
    lam = np.asarray(lam, dtype=float)
    return np.where(lam < 4.0, 4.4086e-5 * np.clip(4.0 - lam, 0.0, None) ** 6.804, 0.0)


#: log F_5/2 on a uniform grid 0..GT_LAMBDA_MAX; interpolated log-linearly in the kernels.
GT_LOG_TABLE = np.log(gt_f52(_GT_LAM))
_GT_F0 = float(gt_f52(0.0))
_GT_SLOPE0 = float((GT_LOG_TABLE[1] - GT_LOG_TABLE[0]) / (_GT_LAM[1] - _GT_LAM[0]))

# 16-point Gauss-Legendre nodes on [-1, 1]
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


@njit(cache=True)
def _f52(lam, log_table):
    """F_5/2 from the log table; below lambda = 0 (h < 0, contact through the mean
    planes) extrapolated with the slope at 0 (the integral keeps growing smoothly),
    held at lambda = -2."""
    n = log_table.shape[0]
    dl = GT_LAMBDA_MAX / (n - 1)
    if lam >= GT_LAMBDA_MAX:
        return 0.0
    if lam <= 0.0:
        if lam < -2.0:  # 2 sigma of interference: beyond the model, held (no overflow)
            lam = -2.0
        return math.exp(log_table[0] + lam * (log_table[1] - log_table[0]) / dl)
    x = lam / dl
    i = int(x)
    f = x - i
    return math.exp(log_table[i] * (1.0 - f) + log_table[i + 1] * f)


@njit(cache=True)
def _contact_half_angle(c, e, sigma):
    """Half-width [rad] of the shell arc where h = c - e cos(psi) < GT_LAMBDA_MAX sigma
    (the whole shell, pi, when even the thickest film is inside the cut-off)."""
    cosd = (c - GT_LAMBDA_MAX * sigma) / e
    if cosd < -1.0:
        cosd = -1.0
    return math.acos(cosd)


@njit(cache=True)
def asperity_force(ex, ey, c, R, L, sigma, pscale, log_table, glx, glw):
    """Greenwood-Tripp asperity force on the journal of a round bore [N].

    ``F = -R L integral p_a(h(psi)) n dpsi`` with ``h = c - e cos(psi - psi_e)``, over the
    arc where ``h < GT_LAMBDA_MAX sigma`` (16-point Gauss-Legendre).

    Parameters
    ----------
    ex, ey : float
        Journal centre relative to the sleeve centre [m].
    c, R, L : float
        Radial clearance, radius, length [m].
    sigma : float
        Composite roughness [m].
    pscale : float
        K_GT E* [Pa].
    """
    e = math.sqrt(ex * ex + ey * ey)
    hmin = c - e
    if hmin >= GT_LAMBDA_MAX * sigma or e == 0.0:
        return 0.0, 0.0
    half = _contact_half_angle(c, e, sigma)
    s = 0.0
    for k in range(glx.shape[0]):
        psi = half * glx[k]
        cp = math.cos(psi)
        h = c - e * cp
        s += glw[k] * _f52(h / sigma, log_table) * cp
    f = pscale * R * L * half * s
    return -f * ex / e, -f * ey / e


GT_HEAD = 3  # [on, sigma, pscale]


def gt_vector(params: SimulationParams) -> np.ndarray:
    """Flat vector the compiled kernels read for asperity contact in the loop.

    Layout: ``[on, sigma, K_GT E*, log F_5/2 table (601), GL nodes (16), GL weights (16)]``.
    ``on`` is 1 when the wear mode is ``mixed`` with ``asperity_in_loop``.
    """
    sf, wp = params.surface, params.wear
    on = 1.0 if (wp.mode == "mixed" and wp.asperity_in_loop) else 0.0
    head = np.array([on, sf.roughness, sf.gt_constant * sf.e_star])
    return np.concatenate((head, GT_LOG_TABLE, _GL_X, _GL_W))


@njit(cache=True)
def asperity_force_gt(ex, ey, c, R, L, gt):
    """:func:`asperity_force` reading its settings from a :func:`gt_vector` [N]."""
    if gt.shape[0] < GT_HEAD or gt[0] == 0.0:
        return 0.0, 0.0
    n = _GT_N
    table = gt[GT_HEAD : GT_HEAD + n]
    glx = gt[GT_HEAD + n : GT_HEAD + n + 16]
    glw = gt[GT_HEAD + n + 16 : GT_HEAD + n + 32]
    return asperity_force(ex, ey, c, R, L, gt[1], gt[2], table, glx, glw)


#: Nodes of :func:`asperity_table`: log |F| at lambda_min = (c - e)/sigma = 0, 0.1, ...,
#: 5.1. Interpolated with 4-point Lagrange cubics (:func:`asperity_force_tab`) from
#: lambda_min = 0 to 5, within 1e-5 of :func:`asperity_force` there (a test checks);
#: outside it the quadrature is evaluated: through the mean planes, and from 5 to the
#: cut-off at 6, where the contact arc shrinks to nothing and log |F| is not smooth
#: (F_5/2(5) = 2e-8 F_5/2(0): these evaluations are rare and their force negligible).
GT_TAB_STEP = 0.1
GT_TAB_N = 52
GT_TAB_HEAD = 2  # [on, sigma]


@njit(cache=True)
def asperity_table(c, R, L, gt):
    """Asperity-force magnitude of a round bore against its minimum film ratio, for
    repeated evaluation at one clearance (the mobility orbit).

    The force depends on the eccentricity alone and points along it, so one
    quadrature per node (:func:`asperity_force_gt`) replaces one per evaluation.
    Layout: ``[on, sigma, log|F| at lambda = 0, 0.1, ... 5.1]``; ``on`` is 0 when the
    asperities are off or the clearance is below the table's range.
    """
    tab = np.zeros(GT_TAB_HEAD + GT_TAB_N)
    if gt.shape[0] < GT_HEAD or gt[0] == 0.0:
        return tab
    sigma = gt[1]
    if c <= GT_LAMBDA_MAX * sigma:
        return tab  # the centred journal already touches: no table, the quadrature runs
    tab[0] = 1.0
    tab[1] = sigma
    for i in range(GT_TAB_N):
        fx, _ = asperity_force_gt(c - i * GT_TAB_STEP * sigma, 0.0, c, R, L, gt)
        tab[GT_TAB_HEAD + i] = math.log(-fx)
    return tab


@njit(cache=True)
def asperity_force_tab(ex, ey, c, R, L, gt, tab):
    """:func:`asperity_force_gt` through an :func:`asperity_table` of the same bearing
    (the quadrature outside the table's range) [N]."""
    if gt.shape[0] < GT_HEAD or gt[0] == 0.0:
        return 0.0, 0.0
    e = math.sqrt(ex * ex + ey * ey)
    if tab[0] == 0.0 or e == 0.0:
        return asperity_force_gt(ex, ey, c, R, L, gt)
    x = (c - e) / (tab[1] * GT_TAB_STEP)
    if x >= GT_LAMBDA_MAX / GT_TAB_STEP:
        return 0.0, 0.0
    if x < 0.0 or x >= GT_TAB_N - 2:
        return asperity_force_gt(ex, ey, c, R, L, gt)
    i = int(x)
    if i < 1:
        i = 1  # one-sided stencil at the first interval
    t = x - i
    y0 = tab[GT_TAB_HEAD + i - 1]
    y1 = tab[GT_TAB_HEAD + i]
    y2 = tab[GT_TAB_HEAD + i + 1]
    y3 = tab[GT_TAB_HEAD + i + 2]
    lf = (
        -t * (t - 1.0) * (t - 2.0) / 6.0 * y0
        + (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0 * y1
        - (t + 1.0) * t * (t - 2.0) / 2.0 * y2
        + (t + 1.0) * t * (t - 1.0) / 6.0 * y3
    )
    f = math.exp(lf)
    return -f * ex / e, -f * ey / e


def asperity_pressure(h, surface: SurfaceParams, exact: bool = True):
    """Greenwood-Tripp asperity pressure p_a = K E* F_5/2(h/sigma) [Pa].

    Only film ratios below :data:`GT_LAMBDA_MAX` are evaluated (elsewhere p_a = 0), so a
    whole cycle x shell map costs little.

    Parameters
    ----------
    h : array_like
        Local film thickness (mean-plane separation) [m].
    surface : SurfaceParams
        Roughness and materials.
    exact : bool
        F_5/2 from the exact tabulated integral (default; log-linear between table points,
        within 1e-5 of :func:`gt_f52`) or the power-law fit.
    """
    lam = np.asarray(h, dtype=float) / surface.roughness
    if not exact:
        return surface.gt_constant * surface.e_star * gt_f52_fit(lam)
    f = np.zeros_like(lam)
    m = lam < GT_LAMBDA_MAX
    if np.any(m):
        lm = lam[m]
        # log-linear in the exact table (the compiled kernels' rule; 1e-5 relative)
        v = np.exp(np.interp(lm, _GT_LAM, GT_LOG_TABLE))
        neg = lm < 0.0
        v[neg] = _GT_F0 * np.exp(_GT_SLOPE0 * np.maximum(lm[neg], -2.0))
        f[m] = v
    return surface.gt_constant * surface.e_star * f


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
def asperity_load(e, c, R, L, sigma, pscale, log_table, glx, glw):
    """Greenwood-Tripp asperity load of a round bore, ``R L integral p_a dpsi`` [N].

    The scalar load (sum of |p_a| dA) that the mixed Archard law multiplies, where
    :func:`asperity_force` gives the vector; 16-point Gauss-Legendre over the arc where
    ``h < GT_LAMBDA_MAX sigma``, on the whole shell for a centred journal.
    """
    hmin = c - e
    if hmin >= GT_LAMBDA_MAX * sigma:
        return 0.0
    if e <= 0.0:
        return pscale * R * L * 2.0 * math.pi * _f52(c / sigma, log_table)
    half = _contact_half_angle(c, e, sigma)
    s = 0.0
    for k in range(glx.shape[0]):
        s += glw[k] * _f52((c - e * math.cos(half * glx[k])) / sigma, log_table)
    return pscale * R * L * half * s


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
        pressure is ``h = c0 + delta(psi) - e cos(psi - psi_min)`` with c0 the unworn
        clearance (``result.params.bearing.clearance`` minus the mean depth).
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
    if wear_depth is None:
        delta = np.zeros(n_shell)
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
            - e[rows, None] * np.cos(np.radians(psi[None, :] - result.hmin_shell_deg[rows, None]))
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
