"""ModelParams validation: bad values raise ValueError naming field, value, unit and allowed range."""

from __future__ import annotations

import dataclasses
import math

import pytest

from snake.model.params import ModelParams


@pytest.mark.parametrize(
    ("field", "value", "unit"),
    [
        ("n_units", 2, "[-]"),
        ("n_units", 3.0, "[-]"),
        ("half_length", 0.0, "[m]"),
        ("half_length", -0.05, "[m]"),
        ("roll_radius", 0.0, "[m]"),
        ("roll_radius", -0.1, "[m]"),
        ("n_rollers", 2, "[-]"),
        ("roller_radius", 0.06, "[m]"),  # > R/2: the ring's centre circle would be smaller than a roller
        ("roller_radius", 0.0, "[m]"),
        ("roller_half_length", 0.01, "[m]"),  # shorter than the spin radius
        ("roller_half_length", 0.2, "[m]"),  # longer than R
        ("unit_radius", 0.07, "[m]"),  # body would poke through the rollers
        ("half_length", math.nan, "[m]"),
        ("roll_radius", math.inf, "[m]"),
        ("unit_mass", -math.inf, "[kg]"),
        ("kv", math.nan, "[N m s/rad]"),
        ("timestep", 0.0, "[s]"),
        ("contact_timeconst", 0.003, "[s]"),  # < 2 timestep
        ("friction", (1.0, math.nan, 0.0), "[-, m, m]"),
        ("pitch_range", (0.1, 1.0), "[rad]"),
        ("layout", "ring", "[-]"),
        ("drive", "gears", "[-]"),
        ("actuator", "position", "[-]"),
        ("joint_damping", -1.0, "[N m s/rad]"),
    ],
)
def test_bad_params_raise_value_error_naming_field_value_unit(field, value, unit):
    with pytest.raises(ValueError) as err:
        ModelParams(**{field: value})
    msg = str(err.value)
    assert f"ModelParams.{field}" in msg
    assert repr(value) in msg
    assert unit in msg
    assert "allowed" in msg


def test_roller_radius_error_states_ring_bound():
    with pytest.raises(ValueError, match=r"roll_radius/2 = 0\.05"):
        ModelParams(roller_radius=0.051)


def test_params_are_frozen_keyword_only_and_replaceable():
    p = ModelParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.n_units = 9  # type: ignore[misc]
    with pytest.raises(TypeError):
        ModelParams(6)  # type: ignore[misc]
    q = dataclasses.replace(p, n_units=9)
    assert (q.n_units, q.n_links, p.n_units) == (9, 10, 6)
    with pytest.raises(ValueError, match="n_units"):
        dataclasses.replace(p, n_units=1)


def test_defaults_are_the_papers():
    p = ModelParams()
    assert (p.n_units, p.half_length, p.roll_radius, p.n_rollers) == (6, 0.05, 0.1, 8)
    assert (p.layout, p.drive) == ("chain", "coupled")
    assert p.pitch_range == (-math.pi / 2, 2 * math.pi / 3)
    assert p.yaw_range == (-math.pi / 2, math.pi / 2)
