"""Booker's (1965) mobility method: the orbit of a massless journal under a given load.

The load must be carried by the film, ``F_film(e, e_dot) = -F_load``; because every film
model depends on the velocity only through the pure-squeeze velocity
``v_s = e_dot - wbar z x e`` and is positively homogeneous of degree one in it, the
inversion is a Newton fixed point ``v <- J(v)^-1 F`` with the film model's exact velocity
Jacobian (:func:`invert_squeeze`). The orbit over a tabulated load period is classic RK4
in the table index, refined locally near contact (:func:`mobility_orbit`). Used by the
cycle driver (``dynamics="mobility"``) and by the bearing-only orbit
(:mod:`simulator.bearing.orbit`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from simulator import layout as ix
from simulator.bearing.contact import GT_LAMBDA_MAX, asperity_force_tab, asperity_table
from simulator.bearing.film_jacobians import squeeze_force_jac

#: :func:`invert_squeeze` takes a last Newton step without checking its residual once the
#: residual is below this fraction of the load. The velocity then carries a relative error
#: of a few 1e-6 (measured), far below the RK4 truncation error of the orbit, and a
#: typical inversion needs 2.2-2.7 force evaluations instead of 2.7-3.4.
NEWTON_LAST_STEP = 1e-3


@njit(cache=True)
def invert_squeeze(model_id, ex, ey, Fx, Fy, R, L, c, mu, vx0, vy0):
    """Squeeze velocity whose film force on the journal equals (Fx, Fy).

    Because the force is positively homogeneous of degree 1 in v_s (``J(v) v = F(v)``),
    Newton's step is ``v <- J(v)^-1 F`` with J the velocity Jacobian, here the film
    model's own (:func:`simulator.bearing.film_jacobians.squeeze_force_jac`: exact for
    short and finite, one difference for long); it converges once the cavitation region stops moving
    (1-3 iterations from the previous step's velocity).

    Returns
    -------
    vx, vy : float
        Pure-squeeze velocity [m/s].
    """
    fn = math.sqrt(Fx * Fx + Fy * Fy)
    if fn == 0.0:
        return 0.0, 0.0
    vx = vx0
    vy = vy0
    vn = math.sqrt(vx * vx + vy * vy)
    if vn == 0.0 or not math.isfinite(vn):
        # the film pushes the journal opposite to its squeeze motion
        vx = -Fx / fn * 1e-3
        vy = -Fy / fn * 1e-3
        vn = 1e-3
    for _ in range(30):
        f0x, f0y, jxx, jxy, jyx, jyy = squeeze_force_jac(model_id, ex, ey, vx, vy, R, L, c, mu)
        rx = Fx - f0x
        ry = Fy - f0y
        if math.sqrt(rx * rx + ry * ry) < 1e-7 * fn:
            break
        det = jxx * jyy - jxy * jyx
        if det == 0.0 or not math.isfinite(det):
            break
        dvx = (jyy * rx - jxy * ry) / det
        dvy = (jxx * ry - jyx * rx) / det
        # damp large steps that would flip the squeeze direction
        nv = math.sqrt(dvx * dvx + dvy * dvy)
        damped = nv > 2.0 * vn
        if damped:
            dvx *= 2.0 * vn / nv
            dvy *= 2.0 * vn / nv
        vx += dvx
        vy += dvy
        vn = math.sqrt(vx * vx + vy * vy)
        if vn == 0.0:
            vx = -Fx / fn * 1e-6
            vy = -Fy / fn * 1e-6
            vn = 1e-6
        elif not damped and math.sqrt(rx * rx + ry * ry) < NEWTON_LAST_STEP * fn:
            # Newton with the exact Jacobian converges quadratically: the residual after
            # this step is far below the one before it (measured over the 3000 rpm orbits
            # at 100 and 400 um: at most 4e-6 of |F|), so it is not evaluated
            break
    return vx, vy


@njit(cache=True)
def _orbit_rate(x, ex, ey, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab):
    """d e / d k at fractional table index x (periodic linear interpolation).

    ``x`` counts on across periods (only its remainder modulo the table length selects
    the load). ``vg`` (length 9) carries the squeeze velocity between calls: ``vg[0:2]``
    the last solution, ``vg[2:8]`` the last two solutions at distinct x,
    ``(x, vx, vy)`` each, ``vg[8]`` how many of those are set. The Newton iteration
    starts from their linear extrapolation to x (one to two force evaluations instead
    of three to four); only the starting guess depends on it, not the solution.
    """
    n = fx.shape[0]
    i = int(math.floor(x))
    f = x - i
    i = i % n
    j = (i + 1) % n
    Fx = fx[i] * (1.0 - f) + fx[j] * f
    Fy = fy[i] * (1.0 - f) + fy[j] * f
    wb = wbar[i] * (1.0 - f) + wbar[j] * f
    dt = dtdk[i] * (1.0 - f) + dtdk[j] * f
    # a stage point beyond the clearance is evaluated on its boundary
    e = math.sqrt(ex * ex + ey * ey)
    emax = c * (1.0 - 1e-9)
    if e > emax:
        ex *= emax / e
        ey *= emax / e
    # asperities carry part of the load (they depend on e only); nothing to evaluate
    # where the film is thicker than the Greenwood-Tripp cut-off
    ax = 0.0
    ay = 0.0
    if (
        gt.shape[0] >= ix.GT_HEAD
        and gt[ix.GT_ON] != 0.0
        and c - e < GT_LAMBDA_MAX * gt[ix.GT_SIGMA]
    ):
        ax, ay = asperity_force_tab(ex, ey, c, R, L, gt, gtab)
    nh = vg[8]
    gx = vg[0]
    gy = vg[1]
    if nh >= 1.0:
        gx = vg[6]
        gy = vg[7]
        if nh >= 2.0 and x != vg[5]:
            t = (x - vg[5]) / (vg[5] - vg[2])
            if 0.0 < t <= 2.0:
                gx += t * (vg[6] - vg[3])
                gy += t * (vg[7] - vg[4])
    vx, vy = invert_squeeze(model_id, ex, ey, Fx - ax, Fy - ay, R, L, c, mu, gx, gy)
    vg[0] = vx
    vg[1] = vy
    if nh >= 1.0 and x == vg[5]:
        vg[6] = vx
        vg[7] = vy
    else:
        vg[2] = vg[5]
        vg[3] = vg[6]
        vg[4] = vg[7]
        vg[5] = x
        vg[6] = vx
        vg[7] = vy
        vg[8] = min(nh + 1.0, 2.0)
    return (vx - wb * ey) * dt, (vy + wb * ex) * dt


#: Local refinement of the mobility RK4: a sub-step is halved (down to 1/16 of a table
#: interval) while it would move the journal by more than REFINE_GAP times the remaining
#: film thickness. Near contact (eps ~0.999) the squeeze mobility changes within a table
#: interval and a fixed 2-deg step moved the journal many film thicknesses into the
#: sleeve; 16 catches that and keeps h_min within 1.3 % of the coupled model at 4x
#: clearance from 1500 to 3000 rpm (measured).
REFINE_GAP = 16.0


@njit(cache=True)
def _orbit_rk4(x, h, ex, ey, a1x, a1y, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab):
    """One classic RK4 step of the mobility orbit from table position x (rate a1 given).

    Stages 2-4 in one loop: stage s at ``x + f_s h`` from ``e + f_s h a_(s-1)``,
    ``f = (1/2, 1/2, 1)``, weighted ``(2, 2, 1)`` in the sum (the same operations in the
    same order as the unrolled step).
    """
    ax = a1x
    ay = a1y
    sx = a1x
    sy = a1y
    for s in range(3):
        f = 1.0 if s == 2 else 0.5
        ax, ay = _orbit_rate(
            x + f * h, ex + f * h * ax, ey + f * h * ay,
            fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab,
        )  # fmt: skip
        if s == 2:
            sx += ax
            sy += ay
        else:
            sx += 2.0 * ax
            sy += 2.0 * ay
    return ex + h / 6.0 * sx, ey + h / 6.0 * sy


@njit(cache=True)
def mobility_orbit(fx, fy, wbar, dtdk, model_id, R, L, c, mu, periods, e0x, e0y, substeps, gt):
    """Periodic mobility orbit over a tabulated load period (Booker 1965), RK4.

    Parameters
    ----------
    fx, fy : ndarray (n,)
        Film force the journal must receive at each table point [N] (minus the load
        that the rest of the machine applies to the journal).
    wbar : ndarray (n,)
        Mean angular velocity (omega_j + omega_b)/2, counter-clockwise [rad/s].
    dtdk : ndarray (n,)
        Seconds per table interval at each point [s].
    model_id : int
        Film model.
    periods : int
        Periods integrated; the last one is returned.
    e0x, e0y : float
        Initial eccentricity [m].
    substeps : int
        RK4 steps per table interval (refined locally near contact, down to 1/16 of it).
    gt : ndarray
        Asperity-contact vector (:func:`simulator.bearing.contact.gt_vector`; ``np.zeros(1)`` for
        none): the asperities carry part of the load, the film the rest.

    Returns
    -------
    E : ndarray (n + 1, 4)
        ex, ey [m] and squeeze velocity vx, vy [m/s] over the last period (closed: the
        last row is the first of the next period).
    """
    n = fx.shape[0]
    E = np.empty((n + 1, 4))
    ex = e0x
    ey = e0y
    vg = np.zeros(9)
    gtab = asperity_table(c, R, L, gt)
    emax = c * (1.0 - 1e-9)
    h0 = 1.0 / substeps
    for p in range(periods):
        last = p == periods - 1
        for k in range(n):
            if last:
                E[k, 0] = ex
                E[k, 1] = ey
            # RK4 over [k, k + 1) in sub-steps of h0, refined (down to h0 / 16) wherever a
            # step would move the journal by more than REFINE_GAP times the remaining film: near
            # contact the squeeze mobility changes within a fraction of a table interval
            done = 0.0
            first = True
            while done < 1.0 - 1e-12:
                x = p * n + k + done
                a1x, a1y = _orbit_rate(
                    x, ex, ey, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab
                )
                if last and first:
                    E[k, 2] = vg[0]
                    E[k, 3] = vg[1]
                first = False
                gap = c - math.sqrt(ex * ex + ey * ey)
                speed = math.sqrt(a1x * a1x + a1y * a1y)
                hs = min(h0, 1.0 - done)
                while speed * hs > REFINE_GAP * gap and hs > h0 / 16.0:
                    hs *= 0.5
                ex, ey = _orbit_rk4(
                    x, hs, ex, ey, a1x, a1y, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab
                )
                e = math.sqrt(ex * ex + ey * ey)
                if e > emax:
                    ex *= emax / e
                    ey *= emax / e
                done += hs
    E[n, 0] = ex
    E[n, 1] = ey
    _orbit_rate(float(periods * n), ex, ey, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab)
    E[n, 2] = vg[0]
    E[n, 3] = vg[1]
    return E
