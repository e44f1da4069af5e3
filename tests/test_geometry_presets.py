"""Geometry presets by name: the label follows the fields, the presets reach the scenario's controller, and
the clear preset keeps the paper's unit length and bearing drag."""

from __future__ import annotations

import dataclasses

import pytest

from snake.model.params import CUSTOM_GEOMETRY, GEOMETRIES, ModelParams
from snake.run.runner import model_params_for, scenario_for_geometry
from snake.scenarios import get_scenario


def test_default_params_are_the_paper_geometry_and_presets_label_themselves():
    assert ModelParams().geometry == "paper"
    for name in GEOMETRIES:
        p = ModelParams(n_units=9, n_rollers=16).with_geometry(name)
        assert p.geometry == name and (p.n_units, p.n_rollers) == (9, 16)
    assert dataclasses.replace(ModelParams(), roll_radius=0.06, roller_radius=0.012).geometry == CUSTOM_GEOMETRY
    with pytest.raises(ValueError, match="'round'"):
        ModelParams().with_geometry("round")


def test_clear_keeps_unit_length_and_bearing_drag():
    paper, clear = ModelParams(), ModelParams().with_geometry("clear")
    assert clear.half_length == paper.half_length
    # axial drag of a roller at the bottom is d v / b^2 (docs/model.md): the same in both
    assert clear.roller_damping / clear.roller_radius**2 == pytest.approx(paper.roller_damping / paper.roller_radius**2)


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
def test_scenario_and_model_get_the_same_roll_radius(geometry):
    scenario = scenario_for_geometry(get_scenario("fig10"), geometry)
    model = model_params_for(scenario, geometry=geometry, timestep=0.001)
    assert model.geometry == geometry and model.timestep == 0.001
    assert scenario.geometry.roll_radius == model.roll_radius == GEOMETRIES[geometry]["roll_radius"]


def test_model_of_another_geometry_than_the_scenario_is_refused():
    with pytest.raises(ValueError, match="scenario_for_geometry"):
        model_params_for(get_scenario("fig10"), geometry="clear")
