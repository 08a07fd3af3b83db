"""Slider-crank kinematics and the piston-rod equations of motion.

Frame and angles (see ``docs/physics.md``): X horizontal, Y along the cylinder axis
towards the cylinder head, origin at the crank centre, z = X x Y out of the page.
The crank angle ``theta`` is measured from +Y *clockwise* (the crank turns clockwise
seen from the front), so the crank pin (journal) centre is
``r_j = R (sin theta, cos theta)`` and TDC is theta = 0. The rod angle ``phi`` is the
direction from the piston pin to the big end, also clockwise from +Y, so that
``r_b = (b sin phi, y_p + b cos phi)`` and phi = pi at TDC (seed Table II). The
counter-clockwise angular velocities used by the film models are therefore
``omega_j = -theta_dot`` and ``omega_b = -phi_dot``.

The piston-rod pair is described by the big-end centre ``(u, v) = (x_b, y_b)``; with
``s(u) = sqrt(b^2 - u^2)`` the piston pin is at ``y_p = v + s`` and the rod's mass
centre (at ``b_1`` from the piston pin) at ``(beta u, v + (1 - beta) s)``,
``beta = b_1 / b``. Lagrange's equations in (u, v) give

    M(u) [u'', v'']^T + C(u, u') = F_b - F_gas (s'(u), 1)

with F_b the force on the rod at the big end and F_gas = p A the gas force on the
piston. This is eqs 4-5 of the seed written in the big-end coordinates.

All functions here are numba-compiled scalar kernels; ``.py_func`` is the plain-Python
twin used by the tests and the reference integrator.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "rod_mass_matrix",
    "rod_acceleration",
    "pin_kinematics",
    "rigid_rod_state",
    "rigid_bearing_load",
    "rigid_crank_terms",
    "slider_crank",
]


@njit(cache=True)
def pin_kinematics(theta, R):
    """Crank-pin centre and its first two theta-derivatives.

    Returns
    -------
    xj, yj, dxj, dyj, ddxj, ddyj : float
        Position [m], d/dtheta [m/rad], d^2/dtheta^2 [m/rad^2].
    """
    s = math.sin(theta)
    c = math.cos(theta)
    return R * s, R * c, R * c, -R * s, -R * s, -R * c


@njit(cache=True)
def rod_mass_matrix(u, b, beta, m_p, m_b, I_b):
    """Mass matrix of the piston-rod pair in big-end coordinates and its u-derivatives.

    Parameters
    ----------
    u : float
        Big-end x coordinate [m].
    b, beta : float
        Rod length [m] and b_1/b [-].
    m_p, m_b, I_b : float
        Piston mass [kg], rod mass [kg], rod inertia about its centre [kg m^2].

    Returns
    -------
    Muu, Muv, Mvv, dMuu, dMuv, s, s1 : float
        Mass-matrix entries [kg], d/du [kg/m], s(u) [m], s'(u) [-].
    """
    s = math.sqrt(b * b - u * u)
    s1 = -u / s
    s2 = -(b * b) / (s * s * s)
    ob = 1.0 - beta
    Muu = m_p * s1 * s1 + m_b * (beta * beta + ob * ob * s1 * s1) + I_b / (s * s)
    Muv = (m_p + m_b * ob) * s1
    Mvv = m_p + m_b
    dMuu = 2.0 * m_p * s1 * s2 + 2.0 * m_b * ob * ob * s1 * s2 - 2.0 * I_b * s1 / (s * s * s)
    dMuv = (m_p + m_b * ob) * s2
    return Muu, Muv, Mvv, dMuu, dMuv, s, s1


@njit(cache=True)
def rod_acceleration(u, du, Fx, Fy, Fgas, b, beta, m_p, m_b, I_b):
    """Big-end acceleration from the forces on the rod.

    Parameters
    ----------
    u, du : float
        Big-end x position [m] and x velocity [m/s] (the y coordinate does not enter).
    Fx, Fy : float
        Force on the rod at the big end [N].
    Fgas : float
        Gas force on the piston crown, positive pushing the piston down [N].

    Returns
    -------
    ax, ay : float
        Big-end acceleration [m/s^2].
    """
    Muu, Muv, Mvv, dMuu, dMuv, s, s1 = rod_mass_matrix(u, b, beta, m_p, m_b, I_b)
    ru = Fx - Fgas * s1 - 0.5 * dMuu * du * du
    rv = Fy - Fgas - dMuv * du * du
    det = Muu * Mvv - Muv * Muv
    ax = (Mvv * ru - Muv * rv) / det
    ay = (Muu * rv - Muv * ru) / det
    return ax, ay


@njit(cache=True)
def rigid_rod_state(theta, R, b):
    """Rod angle and its theta-derivatives for an ideal (rigid) big end.

    Returns
    -------
    phi, dphi, ddphi : float
        Rod angle [rad] and d/dtheta [-], d^2/dtheta^2 [1/rad].
    """
    lam = R / b
    st = math.sin(theta)
    ct = math.cos(theta)
    q = math.sqrt(1.0 - lam * lam * st * st)
    phi = math.pi - math.asin(lam * st)
    dphi = -lam * ct / q
    ddphi = lam * st / q - lam**3 * st * ct * ct / (q * q * q)
    return phi, dphi, ddphi


@njit(cache=True)
def rigid_bearing_load(theta, dtheta, ddtheta, Fgas, R, b, beta, m_p, m_b, I_b):
    """Force that the crank pin exerts on the rod when the big end is ideal.

    ``F_b = M (r_j' theta'' + r_j'' theta'^2) + C + F_gas (s', 1)``.

    Returns
    -------
    Fx, Fy : float
        Force on the rod at the big end [N]; the pin feels the opposite.
    """
    xj, yj, dxj, dyj, ddxj, ddyj = pin_kinematics(theta, R)
    Muu, Muv, Mvv, dMuu, dMuv, s, s1 = rod_mass_matrix(xj, b, beta, m_p, m_b, I_b)
    ax = dxj * ddtheta + ddxj * dtheta * dtheta
    ay = dyj * ddtheta + ddyj * dtheta * dtheta
    du = dxj * dtheta
    Fx = Muu * ax + Muv * ay + 0.5 * dMuu * du * du + Fgas * s1
    Fy = Muv * ax + Mvv * ay + dMuv * du * du + Fgas
    return Fx, Fy


@njit(cache=True)
def rigid_crank_terms(theta, dtheta, Fgas, R, b, beta, m_p, m_b, I_b):
    """Contribution of an ideal cylinder to the crank equation.

    The generalized force of the pin load on the crank is ``-F_b . r_j'``; splitting
    off the part proportional to theta'' gives ``Q = Q0 - J theta''``.

    Returns
    -------
    J : float
        Equivalent inertia of the piston-rod pair at this angle [kg m^2].
    Q0 : float
        Generalized force on the crank with theta'' = 0 (gas plus velocity terms) [N m].
    """
    xj, yj, dxj, dyj, ddxj, ddyj = pin_kinematics(theta, R)
    Fx1, Fy1 = rigid_bearing_load(theta, 0.0, 1.0, 0.0, R, b, beta, m_p, m_b, I_b)
    J = Fx1 * dxj + Fy1 * dyj
    Fx0, Fy0 = rigid_bearing_load(theta, dtheta, 0.0, Fgas, R, b, beta, m_p, m_b, I_b)
    Q0 = -(Fx0 * dxj + Fy0 * dyj)
    return J, Q0


def slider_crank(theta, omega, R=0.043, b=0.135):
    """Rigid slider-crank positions and velocities at constant crank speed (vectorised).

    Parameters
    ----------
    theta : array_like
        Crank angle from TDC [rad].
    omega : float
        Crank speed [rad/s].
    R, b : float
        Crank radius and rod length [m].

    Returns
    -------
    dict
        ``phi`` [rad], ``phi_dot`` [rad/s], ``y_p`` [m], ``y_p_dot`` [m/s].
    """
    th = np.asarray(theta, dtype=float)
    lam = R / b
    q = np.sqrt(1.0 - (lam * np.sin(th)) ** 2)
    phi = np.pi - np.arcsin(lam * np.sin(th))
    phi_dot = -lam * np.cos(th) / q * omega
    y_p = R * np.cos(th) + b * q
    y_p_dot = (-R * np.sin(th) - R * lam * np.sin(th) * np.cos(th) / q) * omega
    return {"phi": phi, "phi_dot": phi_dot, "y_p": y_p, "y_p_dot": y_p_dot}
