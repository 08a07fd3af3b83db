"""Parameter dataclasses: validation messages, presets, mapping round trip."""

import json

import pytest

from simulator.engine.combustion import calibrate_pressure
from simulator.params import (
    BearingParams,
    ModelOptions,
    OperatingPoint,
    SimulationParams,
    default_preset,
    from_mapping,
    paper_preset,
)


def test_errors_name_parameter_value_and_range():
    """Bad input names the parameter, the value and the allowed range."""
    with pytest.raises(ValueError, match=r"clearance=-1e-05 m is out of range; allowed range"):
        BearingParams(clearance=-1e-5)
    with pytest.raises(ValueError, match=r"speed_rpm=90000.*\[500.0, 6000.0\] rpm"):
        OperatingPoint(90000, 50)
    with pytest.raises(ValueError, match="force_model='magic'"):
        ModelOptions(force_model="magic")
    with pytest.raises(ValueError, match="unknown field"):
        default_preset(bearing__clearence=1e-4)


def test_half_factor_only_with_the_long_model():
    """The printed 1/2 of eqs 23-24 belongs to the long-bearing formulas only."""
    assert ModelOptions(force_model="long", half_factor=True).half_factor
    with pytest.raises(ValueError, match="half_factor"):
        ModelOptions(force_model="short", half_factor=True)


def test_presets_are_the_papers_table1():
    """Table I values in both presets; the presets differ in the film model and wear law."""
    for p in (paper_preset(), default_preset()):
        assert (p.bearing.radius, p.bearing.length, p.bearing.clearance) == (0.024, 0.02, 1e-4)
        assert p.bearing.viscosity == 0.03 and p.engine.crank_inertia == 0.1
        assert (p.engine.rod_mass, p.engine.piston_mass, p.engine.rod_length) == (
            0.693,
            0.467,
            0.135,
        )
    assert paper_preset().options.force_model == "long"
    assert paper_preset().wear.mode == "paper"
    assert default_preset().wear.mode == "mixed"


def test_mapping_round_trip():
    """SimulationParams -> dict -> JSON -> SimulationParams (Gymnasium's EnvSpec.to_json
    turns dataclass kwargs into dicts, so mappings are accepted wherever dataclasses are)."""
    p = default_preset(bearing__clearance=2e-4)
    d = json.loads(json.dumps(p.to_dict()))
    q = from_mapping(SimulationParams, d)
    assert q == p


def test_unreachable_load_is_refused_by_name():
    """A brake torque above what a naturally aspirated engine can make at that speed (intake
    pressure above 1.05 bar) is refused with the load and speed named."""
    p = default_preset()
    with pytest.raises(ValueError, match=r"load_nm=200.*speed_rpm=5500"):
        calibrate_pressure(OperatingPoint(5500, 200), p.engine, p.combustion, p.friction)
