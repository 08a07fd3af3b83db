"""The batched surrogate response, shared by the single env (:mod:`envs.bearing_wear`)
and the vector env (:mod:`envs.vector`): both import it from here, neither imports the
other for it."""

from __future__ import annotations

import numpy as np

from simulator.vibration.features import FEATURE_NAMES

__all__ = ["surrogate_response"]

_I_SPEED = FEATURE_NAMES.index("speed_rpm")
_I_LOAD = FEATURE_NAMES.index("load_nm")


def surrogate_response(table, q, wear_multiplier, rngs):
    """Batched surrogate response; one ``standard_normal`` draw per env from ``rngs[i]``.

    Parameters
    ----------
    table : ResponseTable
    q : ndarray (N, 5)
        Rows of speed [rpm], load [N m], log clearance [log m], viscosity [Pa s],
        log roughness [log m].
    wear_multiplier : ndarray (N,)
    rngs : sequence of numpy.random.Generator
        One per row.

    Returns
    -------
    dict
        ``wear_rate`` [m^3/s] with each unit's multiplier, ``hmin`` [m],
        ``hmin_shell_deg``, ``eccentricity``, ``features`` (N, F), ``se_profile``.
    """
    out, rate = table.query_packed(q)
    sl = table._slices
    nf = len(FEATURE_NAMES)
    noise = np.empty((len(rngs), nf))
    for i, g in enumerate(rngs):
        noise[i] = g.standard_normal(nf)
    feats = out[:, sl["feat_mean"]] + out[:, sl["feat_std"]] * noise
    feats[:, _I_SPEED] = q[:, 0]
    feats[:, _I_LOAD] = q[:, 1]
    return {
        "wear_rate": rate * wear_multiplier,
        "hmin": out[:, sl["hmin"].start],
        "hmin_shell_deg": out[:, sl["hmin_shell_deg"].start],
        "eccentricity": out[:, sl["eccentricity"].start],
        "features": feats,
        "se_profile": out[:, sl["se_profile"]],
    }
