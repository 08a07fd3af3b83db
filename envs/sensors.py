"""Sensors beside the vibration: an acoustic-emission (AE) channel that sees asperity contact.

The envelope features of the vibration (:mod:`simulator.vibration`) are built to see the
knock of a loose big end; they carry no usable information on a unit's oil viscosity or
surface roughness (``experiments/results/rl/information.md``: cross-validated R^2 at most
+0.01), which decide how hard a unit can be run. Mixed lubrication is what AE sensors on
journal bearings are used to detect: the AE RMS level rises with asperity contact and
tracks the friction power of the contacts (Mokhtari et al. 2020, Lubricants 8(3) 29, dry,
mixed and fluid friction of journal bearings told apart from AE; Lubricants 11(2) 37,
2023, Montanuniversitaet Leoben: friction power predicted from AE RMS and spectra).

Model. The asperity friction power of the bearing is

    P_asp = mu_b * W_asp * U = mu_b * Vdot_table * H_table / K_table            [W]

where ``W_asp U`` (asperity load times sliding speed, cycle mean) follows from Archard's
law ``Vdot = K W_asp U / H`` at the table's wear coefficient and hardness, and ``mu_b`` is
the boundary friction coefficient. The kernel's wear rate carries the unit's multiplier,
the layer's hardness, the accelerated-test knob and the oil's ageing and contamination
factor; none of those changes the contact, so they are divided out. Under
``wear_growth="run-in"`` (v2) the rate read is the mixed-lubrication part after the run-in
factor (the conformed scar carries more of the load on its film, so less on the asperities);
the three-body abrasion by the oil's particles is not in it. The channel reads

    L = 10 log10(1 + P_asp / P_ref) + sigma_dB * z,    z ~ N(0, 1)                 [dB]

a level above the sensor's background, with ``P_ref`` the asperity friction power that
lifts the reading 3 dB above the background and ``sigma_dB`` the spread of one interval's
reading. ``z`` is drawn from the env's ``np_random`` after every other draw of the step
(and of the reset), one per env, so a seed gives the same numbers in the single and the
vector env. The reading is of the state at the end of the interval (the clearance the next
decision is taken at), as the ``state`` observation's wear rate is.

``P_ref`` and ``sigma_dB`` are a modelling choice, not measured values (no source gives
an AE background in watts of asperity friction): the defaults put the background below
the contact of the gentle set-points and the harsh corner 40-50 dB above it (the probe in
``docs/evaluation.md``). A study that depends on the channel should vary them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

from simulator._validation import ValidationError, check_range

__all__ = ["AESensor", "ae_sensor_from", "AE_BOUNDS_DB"]

#: Bounds of the AE observation [dB] (values are clipped into them).
AE_BOUNDS_DB = (-30.0, 300.0)


@dataclass(frozen=True)
class AESensor:
    """The acoustic-emission channel of ``obs_mode="features+ae"``.

    Attributes
    ----------
    reference_power_w : float
        Asperity friction power that lifts the reading 3 dB above the background [W],
        in [1e-12, 1e3]. Default 1e-6 W (a modelling choice: module docstring).
    noise_db : float
        Standard deviation of one interval's reading [dB], in [0, 20]. Default 1 dB.
    boundary_friction : float
        Boundary friction coefficient of the asperity contacts [-], in (0, 1]. Default
        0.1 (boundary-lubricated sliding, typically 0.05-0.15: Hutchings & Shipway,
        Tribology, 2nd ed. 2017, ch. 4).
    """

    reference_power_w: float = 1e-6
    noise_db: float = 1.0
    boundary_friction: float = 0.1

    def __post_init__(self):
        check_range("reference_power_w", self.reference_power_w, 1e-12, 1e3, unit="W")
        check_range("noise_db", self.noise_db, 0.0, 20.0, unit="dB")
        check_range("boundary_friction", self.boundary_friction, 0.0, 1.0, lo_open=True)

    def friction_power_w(self, rate_m3_h, scale, hardness_pa, k_table) -> float:
        """Asperity friction power [W] behind the degradation kernel's mixed-lubrication
        wear rate ``rate_m3_h`` [m^3/h] (``O_RATE_MIX``: before the oil's wear factor; under
        ``wear_growth="run-in"`` after the run-in and without the abrasion) in a layer of
        rate scale ``scale`` (the unit's ``U[U_SCALE + layer]``), for a table computed at
        hardness ``hardness_pa`` [Pa] and wear coefficient ``k_table`` [-]."""
        if not scale > 0.0 or not rate_m3_h > 0.0:
            return 0.0
        return self.boundary_friction * (rate_m3_h / (3600.0 * scale)) * hardness_pa / k_table

    def level_db(self, power_w, z) -> float:
        """The reading [dB] for the friction power ``power_w`` [W] and one standard normal
        draw ``z``, clipped into :data:`AE_BOUNDS_DB` (scalar arithmetic, so that the
        single and the vector env give the same bits)."""
        lv = 10.0 * math.log10(1.0 + power_w / self.reference_power_w) + self.noise_db * z
        return min(max(lv, AE_BOUNDS_DB[0]), AE_BOUNDS_DB[1])

    def read(self, rate_m3_h, scale, table_surface, rng) -> float:
        """One reading [dB]: :meth:`friction_power_w` then :meth:`level_db` with one
        ``rng.standard_normal()`` (``table_surface``: (hardness [Pa], K [-]))."""
        p = self.friction_power_w(rate_m3_h, scale, *table_surface)
        return self.level_db(p, float(rng.standard_normal()))


def ae_sensor_from(value) -> AESensor:
    """An :class:`AESensor` from None (the defaults), an instance or a mapping of its
    fields (unknown keys are refused by name)."""
    if value is None:
        return AESensor()
    if isinstance(value, AESensor):
        return value
    if isinstance(value, Mapping):
        names = {f.name for f in fields(AESensor)}
        bad = sorted(set(value) - names)
        if bad:
            raise ValidationError(f"ae_sensor has unknown field(s) {bad}; allowed: {sorted(names)}")
        return AESensor(**dict(value))
    raise ValidationError(
        f"ae_sensor={value!r} must be None, an AESensor or a mapping of its fields "
        f"{[f.name for f in fields(AESensor)]}"
    )

