"""Hydrodynamic film-force models of a plain journal bearing: the dispatchers.

Every model returns the force that the oil film exerts **on the journal**,
``(Fx, Fy)`` [N], in the global right-handed frame.  The force on the sleeve is
its negative.

Conventions (shared with the dynamics code)
-------------------------------------------
* Sleeve (bearing) centre at the origin, journal centre at ``e = (ex, ey)`` [m].
* ``de = (dex, dey)`` [m/s] is the journal-centre velocity relative to the sleeve
  centre; ``omega_j``, ``omega_b`` [rad/s] are the absolute angular velocities of
  journal and sleeve (counter-clockwise positive).
* Shell angle ``theta`` with outward normal ``n = (cos theta, sin theta)``; round
  bore film thickness ``h = c - e . n``.
* Reynolds equation (both surfaces moving tangentially)::

      (1/R^2) d/dtheta(h^3 dp/dtheta) + d/dz(h^3 dp/dz)
          = 6 mu (omega_j + omega_b) dh/dtheta + 12 mu dh/dt

  whose right side equals ``-12 mu (v_s . n)`` with the *pure-squeeze velocity*
  ``v_s = de - wbar (z_hat x e) = (dex + wbar ey, dey - wbar ex)``,
  ``wbar = (omega_j + omega_b)/2`` (Booker 1965).  Each closed-form model is
  therefore a function of ``(e, v_s)`` only: ``squeeze_force`` takes ``v_s``,
  ``film_force`` takes the kinematic state.
* Positive pressure only (Guembel / half-Sommerfeld).

The models live by concept: the closed forms (short, long, the paper's long form) in
:mod:`simulator.bearing.film_closed_form`, the finite-length FD-impedance table in
:mod:`simulator.bearing.film_finite_table`, the velocity and radial Jacobians in
:mod:`simulator.bearing.film_jacobians`; the FD Reynolds solver itself in
:mod:`simulator.bearing.reynolds`. This module holds the model ids, the compiled
dispatchers and the pressure field of each model.

Near contact
------------
``eps = |e|/c >= 1`` is geometrically impossible.  All models cap the
eccentricity ratio internally at :data:`~simulator.bearing.film_closed_form.EPS_MAX`
``= 1 - 1e-9`` (the direction of ``e`` is kept) so they never return NaN or inf for
``eps`` up to and beyond 1; the dynamics adds a contact model on top
(:mod:`simulator.bearing.contact`).

See ``docs/films.md`` for the equations, the departures from the seed paper as
printed, and the validity ranges.

References
----------
.. [1] Booker, J. F. (1965). Dynamically loaded journal bearings: mobility
   method of solution. J. Basic Eng. 87, 537-546.
.. [2] Ocvirk, F. W. (1952). Short-bearing approximation for full journal
   bearings. NACA TN 2808.
.. [3] Pinkus, O. and Sternlicht, B. (1961). Theory of Hydrodynamic
   Lubrication. McGraw-Hill.
.. [4] van de Vrande, B. L. (2001). Nonlinear dynamics of elementary rotor
   systems with compliant plain journal bearings. PhD thesis, TU Eindhoven.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from simulator._validation import check_bearing_state, check_choice, check_finite_array, check_range
from simulator.bearing.film_closed_form import (
    _long_pressure_nd,
    _polar,
    long_squeeze_force,
    short_squeeze_force,
)
from simulator.bearing.film_finite_table import finite_squeeze_force

__all__ = [
    "MODEL_IDS",
    "PressureField",
    "squeeze_force",
    "film_force",
    "pressure_field",
]


#: Integer ids of the film models, for the njit dispatchers.
MODEL_IDS = {"long": 0, "short": 1, "finite": 2}


@njit(cache=True)
def squeeze_force(model_id, ex, ey, vx, vy, R, L, c, mu):
    """Film force on the journal for model ``model_id`` (see :data:`MODEL_IDS`).

    Parameters
    ----------
    model_id : int
        0 long, 1 short, 2 finite.
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    vx, vy : float
        Pure-squeeze velocity ``v_s`` [m/s].
    R, L, c : float
        Radius, length and radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].

    Returns
    -------
    Fx, Fy : float
        Film force on the journal [N].
    """
    if model_id == 1:
        return short_squeeze_force(ex, ey, vx, vy, R, L, c, mu)
    elif model_id == 0:
        return long_squeeze_force(ex, ey, vx, vy, R, L, c, mu)
    else:
        return finite_squeeze_force(ex, ey, vx, vy, R, L, c, mu)


@njit(cache=True)
def film_force(model_id, ex, ey, dex, dey, omega_j, omega_b, R, L, c, mu):
    """Film force on the journal from the kinematic state.

    Forms ``v_s = (dex + wbar ey, dey - wbar ex)``, ``wbar = (omega_j +
    omega_b)/2`` and calls :func:`squeeze_force`.

    Parameters
    ----------
    model_id : int
        0 long, 1 short, 2 finite (see :data:`MODEL_IDS`).
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    dex, dey : float
        Journal-centre velocity relative to the sleeve centre [m/s].
    omega_j, omega_b : float
        Absolute angular velocities of journal and sleeve [rad/s].
    R, L, c : float
        Radius, length and radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].

    Returns
    -------
    Fx, Fy : float
        Film force on the journal [N]; the force on the sleeve is its negative.
    """
    wbar = 0.5 * (omega_j + omega_b)
    return squeeze_force(model_id, ex, ey, dex + wbar * ey, dey - wbar * ex, R, L, c, mu)


@dataclass(frozen=True)
class PressureField:
    """Film pressure on a (theta, z) grid.

    Attributes
    ----------
    theta : ndarray, shape (n_theta,)
        Shell angles [rad].
    z : ndarray, shape (n_z,)
        Axial positions, ``-L/2 .. L/2`` [m].
    p : ndarray, shape (n_theta, n_z)
        Pressure, positive part only [Pa].
    """

    theta: np.ndarray
    z: np.ndarray
    p: np.ndarray


def pressure_field(model, ex, ey, dex, dey, omega_j, omega_b, R, L, c, mu, n_theta=360, n_z=21):
    """Pressure field of a film model.

    Parameters
    ----------
    model : {"short", "long", "finite"}
        Film model; ``"finite"`` is the FD Reynolds solution (half-Sommerfeld)
        on the requested grid (``n_z - 1`` must be even).
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    dex, dey : float
        Journal-centre velocity relative to the sleeve centre [m/s].
    omega_j, omega_b : float
        Absolute angular velocities of journal and sleeve [rad/s].
    R, L, c : float
        Radius, length and radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].
    n_theta : int, default 360
        Number of angles, ``theta = 2 pi i / n_theta`` [-].
    n_z : int, default 21
        Number of axial points including both ends [-].

    Returns
    -------
    PressureField
        Grid and pressure [Pa]; the long-bearing pressure is independent of z
        and broadcast over it.
    """
    check_choice("model", model, tuple(MODEL_IDS))
    R, L, c, mu = check_bearing_state(R, L, c, mu, ex, ey, dex, dey, omega_j, omega_b)
    n_theta = int(check_range("n_theta", n_theta, 4, 1 << 20))
    n_z = int(check_range("n_z", n_z, 2, 1 << 16))
    if model == "finite":
        if (n_z - 1) % 2:
            raise ValueError(f"n_z={n_z}: n_z - 1 must be even for model='finite'")
        from simulator.bearing.reynolds import solve_reynolds

        s = solve_reynolds(
            ex, ey, dex, dey, omega_j, omega_b, R, L, c, mu, n_theta=n_theta, n_z=n_z - 1
        )
        return PressureField(theta=s.theta, z=s.z, p=s.p)
    theta = 2.0 * np.pi * np.arange(n_theta) / n_theta
    z = np.linspace(-0.5 * L, 0.5 * L, n_z)
    wbar = 0.5 * (omega_j + omega_b)
    vx, vy = dex + wbar * ey, dey - wbar * ex
    eps, cp, sp = _polar.py_func(float(ex), float(ey), c)
    ecx, ecy = eps * c * cp, eps * c * sp
    if model == "short":
        h = c - ecx * np.cos(theta) - ecy * np.sin(theta)
        vn = np.maximum(vx * np.cos(theta) + vy * np.sin(theta), 0.0)
        p = (6.0 * mu * vn / h**3)[:, None] * (0.25 * L * L - z**2)[None, :]
    else:
        vr = vx * cp + vy * sp
        vt = -vx * sp + vy * cp
        psi = theta - math.atan2(sp, cp)
        pn = np.array([_long_pressure_nd.py_func(eps, vr, vt, s) for s in psi])
        p1 = np.maximum(6.0 * mu * R * R / c**3 * pn, 0.0)
        p = np.repeat(p1[:, None], n_z, axis=1)
    check_finite_array("p", p)
    return PressureField(theta=theta, z=z, p=p)
