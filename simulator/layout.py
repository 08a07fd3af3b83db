"""Layout of the flat parameter vectors that the compiled (numba) kernels read.

The kernels take one float64 vector instead of the parameter dataclasses
(:mod:`simulator.params`) for speed; this module is the one place that says which
entry is which. Every kernel indexes through the names below (module-level integers,
which numba freezes as compile-time constants: no cost against literal indices).

``P`` (built by :func:`simulator.dynamics.param_vector.parameter_vector`) is the
:data:`P_NAMES` block of :data:`N_P` entries, followed at offset :data:`N_P` by the
Greenwood-Tripp asperity vector ``gt`` (:func:`simulator.bearing.contact.gt_vector`),
whose own layout is the ``GT_*`` indices: a head ``[on, sigma, pscale]``, the log
``F_5/2`` table and the 16-point Gauss-Legendre nodes and weights. ``gt`` is also passed
on its own (the mobility orbit), so its indices are relative to its start.

It sits at the top of the package, beside :mod:`simulator.params`, because the engine,
the bearing and the dynamics all read it and it imports nothing.
"""

from __future__ import annotations

__all__ = ["P_NAMES", "PI", "N_P", "N_COUPLED", "N_MOBILITY"]

#: Names of the entries of ``P``, in vector order (SI units).
P_NAMES = (
    "R",  # crank radius [m]
    "b",  # rod length [m]
    "beta",  # rod centre of mass from the big end / rod length [-]
    "m_p",  # piston mass [kg]
    "m_b",  # rod mass [kg]
    "I_b",  # rod inertia about its centre of mass [kg m^2]
    "I_c",  # crank (and flywheel) inertia [kg m^2]
    "A_piston",  # piston area [m^2]
    "Rb",  # bearing radius [m]
    "Lb",  # bearing length [m]
    "c",  # radial clearance [m]
    "mu",  # oil viscosity [Pa s]
    "model_id",  # film model (simulator.bearing.films.MODEL_IDS)
    "film_scale",  # film-force factor (0.5 with the paper's half factor) [-]
    "omega_set",  # speed set-point [rad/s]
    "T_set",  # load-torque set-point [N m]
    "kp",  # dynamometer proportional gain [N m s/rad]
    "ki",  # dynamometer integral gain [N m/rad]
    "fr_c0",  # friction law coefficients (seed eq 7)
    "fr_c1",
    "fr_c2",
    "Vd_cm3",  # displacement [cm^3]
    "h_contact",  # film thickness below which hard contact acts [m]
    "k_contact",  # contact stiffness [N/m^1.5]
    "d_contact",  # contact damping (Hunt-Crossley) [s/m]
    "tdc0",  # firing-TDC angle of each cylinder [rad]
    "tdc1",
    "tdc2",
    "tdc3",
    "k_mon",  # index of the monitored cylinder (0-3)
    "p_crankcase",  # crankcase pressure [Pa]
)
#: Index of each name in ``P``.
PI = {name: i for i, name in enumerate(P_NAMES)}
#: Length of the named block; the asperity vector starts here.
N_P = len(P_NAMES)

CRANK_R = PI["R"]
ROD_B = PI["b"]
ROD_BETA = PI["beta"]
M_PISTON = PI["m_p"]
M_ROD = PI["m_b"]
I_ROD = PI["I_b"]
I_CRANK = PI["I_c"]
A_PISTON = PI["A_piston"]
BRG_R = PI["Rb"]
BRG_L = PI["Lb"]
BRG_C = PI["c"]
VISC = PI["mu"]
MODEL_ID = PI["model_id"]
FILM_SCALE = PI["film_scale"]
OMEGA_SET = PI["omega_set"]
T_SET = PI["T_set"]
KP = PI["kp"]
KI = PI["ki"]
FR_C0 = PI["fr_c0"]
FR_C1 = PI["fr_c1"]
FR_C2 = PI["fr_c2"]
VD_CM3 = PI["Vd_cm3"]
H_CONTACT = PI["h_contact"]
K_CONTACT = PI["k_contact"]
D_CONTACT = PI["d_contact"]
TDC0 = PI["tdc0"]  # cylinder k at TDC0 + k
K_MON = PI["k_mon"]
P_CRANKCASE = PI["p_crankcase"]

#: Asperity vector ``gt``: head entries (relative to its start).
GT_ON = 0  # 1.0 when the asperities carry load, else 0.0
GT_SIGMA = 1  # combined roughness [m]
GT_PSCALE = 2  # K_GT E* [Pa]
GT_HEAD = 3
#: Nodes of the log F_5/2 table (uniform in h/sigma over 0..GT_LAMBDA_MAX).
GT_TABLE_N = 601
#: Gauss-Legendre nodes of the contact-arc quadrature.
GT_GL_N = 16
GT_TABLE = GT_HEAD
GT_GLX = GT_TABLE + GT_TABLE_N
GT_GLW = GT_GLX + GT_GL_N
GT_LEN = GT_GLW + GT_GL_N

#: State sizes: coupled ``[theta_dot, ex, ey, ex_dot, ey_dot, z, t]``, mobility
#: ``[theta_dot, ex, ey, z, t]``.
N_COUPLED = 7
N_MOBILITY = 5
