"""Packing of the parameter dataclasses into the flat vector of the compiled kernels.

The layout (names and integer indices) is defined in :mod:`simulator.layout`;
this module fills it from a :class:`~simulator.params.SimulationParams` and an
:class:`~simulator.params.OperatingPoint`.
"""

from __future__ import annotations

import math

import numpy as np

from simulator.bearing.contact import gt_vector
from simulator.bearing.films import MODEL_IDS
from simulator.layout import N_P, PI
from simulator.params import OperatingPoint, SimulationParams

__all__ = [
    "parameter_vector",
]


P_ATM = 101325.0  # crankcase pressure [Pa]


def parameter_vector(params: SimulationParams, op: OperatingPoint) -> np.ndarray:
    """Pack parameters into the flat vector the compiled kernels read.

    Layout: :data:`simulator.layout.P_NAMES`, then the asperity-contact vector of
    :func:`simulator.bearing.contact.gt_vector`.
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
