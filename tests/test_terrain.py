"""Terrain (snake.model.terrain): spec strings, the compiled ground against the requested geometry (MuJoCo's
own ray caster and geom frames as the independent measure), the ground-frame readout on a slope against the
same physics on a flat floor with gravity turned, and the command line's terrain options."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from snake.backends.base import PlanarState
from snake.backends.mujoco_backend import MujocoBackend, MujocoSettings
from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.model.terrain import (
    MAX_SLOPE_DEG,
    PEG_HEIGHT,
    PEG_RADIUS,
    STEP_LENGTH,
    TERRAIN_X0,
    Terrain,
    ground_frame,
    heightfield_axes,
    heightfield_heights,
    max_height_in,
    parse_terrain,
)
from snake.scenarios import get_scenario

#: MuJoCo computes in double precision; the ray-plane and geom-frame values below are a few operations from the
#: inputs, so they agree to round-off (1e-12 m or rad would do; 1e-9 leaves room for the ray's normalisation).
GEOMETRY_TOL = 1e-9
#: The height field is stored as float32 in MjModel.hfield_data, normalised to [0, 1] and scaled by the
#: elevation (<= 0.2 m here): float32's 6e-8 relative step times 0.2 m is 1.2e-8 m; 1e-6 m covers the bilinear
#: ray hit in the cell too (the rays below hit grid nodes exactly).
HFIELD_TOL = 1e-6


# ------------------------------------------------------------------------------------------------ parsing
@pytest.mark.parametrize(
    ("spec", "expected", "canonical"),
    [
        ("flat", Terrain(), "flat"),
        ("slope:5", Terrain(kind="slope", slope_deg=5.0), "slope:5"),
        ("slope:-12.5", Terrain(kind="slope", slope_deg=-12.5), "slope:-12.5"),
        ("rough:0.01", Terrain(kind="rough", amplitude=0.01, wavelength=0.2, seed=0), "rough:0.01:0.2:0"),
        ("rough:0.02:0.5", Terrain(kind="rough", amplitude=0.02, wavelength=0.5), "rough:0.02:0.5:0"),
        ("rough:0.02:0.5:7", Terrain(kind="rough", amplitude=0.02, wavelength=0.5, seed=7), "rough:0.02:0.5:7"),
        ("steps:0.01", Terrain(kind="steps", step_height=0.01), "steps:0.01"),
        ("pegs:0.3", Terrain(kind="pegs", peg_spacing=0.3), "pegs:0.3"),
    ],
)
def test_every_kind_parses_with_its_defaults_and_round_trips(spec, expected, canonical):
    terrain = parse_terrain(spec)
    assert terrain == expected
    assert terrain.spec == canonical
    assert parse_terrain(terrain.spec) == terrain
    assert terrain.is_flat == (spec == "flat")
    assert ModelParams(terrain=spec).terrain == canonical  # stored canonical: config.json round-trips


@pytest.mark.parametrize(
    ("spec", "named"),
    [
        ("slope:abc", "DEG must be a number in (-45, 45) deg, got 'abc'"),
        (f"slope:{MAX_SLOPE_DEG}", "DEG must be"),
        ("slope:nan", "DEG must be"),
        ("slope", "the form is slope:DEG"),
        ("slope:5:1", "the form is slope:DEG"),
        ("rough:0", "AMPLITUDE must be"),
        ("rough:0.01:0.01", "WAVELENGTH must be"),
        ("rough:0.01:0.2:-1", "SEED must be an integer >= 0"),
        ("rough:0.01:0.2:1.5", "SEED must be an integer >= 0"),
        ("steps:-0.01", "HEIGHT must be"),
        ("pegs:0.05", "SPACING must be"),
        ("hills:3", "unknown kind 'hills'"),
        ("", "unknown kind ''"),
    ],
)
def test_a_bad_spec_is_a_value_error_naming_the_part(spec, named):
    with pytest.raises(ValueError, match="terrain") as info:
        parse_terrain(spec)
    assert named in str(info.value)
    with pytest.raises(ValueError, match=r"ModelParams\.terrain"):
        ModelParams(terrain=spec)


def test_terrain_fields_are_validated_by_kind():
    with pytest.raises(ValueError, match="slope DEG"):
        Terrain(kind="slope", slope_deg=60.0)
    with pytest.raises(ValueError, match="kind 'hill'"):
        Terrain(kind="hill")


# ------------------------------------------------------------------------------------------- height field
def test_height_field_is_set_by_its_seed_alone():
    a, b = (heightfield_heights(parse_terrain("rough:0.01:0.2:3")) for _ in range(2))
    other = heightfield_heights(parse_terrain("rough:0.01:0.2:4"))
    assert np.array_equal(a, b)
    assert not np.allclose(a, other)
    # peak-to-mean amplitude as documented; the field covers the paper's path x 0..6 m with margin
    assert np.abs(a).max() == pytest.approx(0.01, rel=1e-12)
    assert abs(a.mean()) < 1e-12
    x, y = heightfield_axes(parse_terrain("rough:0.01"))
    assert x[0] <= -1.0 and x[-1] >= 7.0 and y[0] <= -1.5 and y[-1] >= 1.5
    models = [build_model(ModelParams(terrain=s))[0] for s in ("rough:0.01:0.2:3", "rough:0.01:0.2:3",
                                                                 "rough:0.01:0.2:4")]
    assert np.array_equal(models[0].hfield_data, models[1].hfield_data)
    assert not np.array_equal(models[0].hfield_data, models[2].hfield_data)


def _ray_down(model, data, x, y, top=1.0):
    """Height [m] of the first geom below (x, y) and its id, by MuJoCo's ray caster (aim where no robot is)."""
    geom = np.array([-1], dtype=np.int32)
    dist = mujoco.mj_ray(model, data, np.array([x, y, top]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
    return top - dist, int(geom[0])


def test_compiled_height_field_surface_is_the_heights_array():
    terrain = parse_terrain("rough:0.03:0.3:1")
    model, _ = build_model(ModelParams(terrain=terrain.spec))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    h = heightfield_heights(terrain)
    x, y = heightfield_axes(terrain)
    rng = np.random.default_rng(0)
    hfield_geom = model.geom(names.TERRAIN_GEOM).id
    for r, c in zip(rng.integers(1, y.size - 1, 20), rng.integers(1, x.size - 1, 20), strict=True):
        if x[c] > -1.0 and abs(y[r]) < 1.0:
            continue  # where the snake stands at qpos0
        z, geom = _ray_down(model, data, x[c], y[r])
        assert geom == hfield_geom
        assert z == pytest.approx(h[r, c], abs=HFIELD_TOL)
    # the floor plane lies at the field's lowest point, outside the field
    z, geom = _ray_down(model, data, 9.0, 0.0)
    assert geom == model.geom(names.FLOOR_GEOM).id and z == pytest.approx(h.min(), abs=HFIELD_TOL)


# ------------------------------------------------------------------------------------------------- slope
@pytest.mark.parametrize("deg", [5.0, -10.0, 30.0])
def test_slope_floor_normal_and_height_are_the_requested_angle(deg):
    model, _ = build_model(ModelParams(terrain=f"slope:{deg}"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    normal = data.geom(names.FLOOR_GEOM).xmat.reshape(3, 3)[:, 2]
    assert math.degrees(math.acos(normal[2])) == pytest.approx(abs(deg), abs=GEOMETRY_TOL)
    assert normal[1] == pytest.approx(0.0, abs=GEOMETRY_TOL)  # tilted about the world y axis
    # +x climbs for deg > 0: MuJoCo's ray caster finds the plane at z = x tan(deg)
    z, geom = _ray_down(model, data, 2.0, -2.0, top=3.0)
    assert geom == model.geom(names.FLOOR_GEOM).id
    assert z == pytest.approx(2.0 * math.tan(math.radians(deg)), abs=GEOMETRY_TOL)
    R, origin = ground_frame(parse_terrain(f"slope:{deg}"))
    assert np.allclose(R[:, 2], normal, atol=GEOMETRY_TOL) and not origin.any()
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-15)


#: Slope vs the flat floor with gravity R^T g: the same physics in two frames, computed with differently
#: rounded contact geometry, so the runs drift apart by round-off amplified through contact events; after 0.2 s
#: (the fig9 shape slides a few cm and reaches ~0.3 m/s) 1e-4 m / 1e-4 rad / 5e-4 m/s is 1/100 or less of what
#: the slide itself moves in that time, and a frame error (a sign, a missing transpose) would be O(1) of it.
EQUIVALENT_POS_TOL = 1e-4
EQUIVALENT_ANGLE_TOL = 1e-4
EQUIVALENT_VEL_TOL = 5e-4


@pytest.mark.parametrize("deg", [5.0, -10.0])
def test_slope_readout_equals_flat_floor_with_turned_gravity(deg):
    """The ground-frame readout on the tilted floor is the world readout of an untilted floor under gravity
    R^T g (an independent computation of the same motion)."""
    omega, phi, gamma = get_scenario("fig9").initial_state()
    R, _ = ground_frame(parse_terrain(f"slope:{deg}"))
    readouts = []
    for terrain in (f"slope:{deg}", "flat"):
        backend = MujocoBackend(
            params=ModelParams(terrain=terrain), control_dt=0.01, settings=MujocoSettings(settle_time=0.2)
        )
        if terrain == "flat":
            backend.model.opt.gravity[:] = R.T @ np.array([0.0, 0.0, -9.81])
        backend.reset(PlanarState(omega, phi, gamma))
        readouts.append(backend.readout)
    slope, flat = readouts
    assert np.abs(flat.omega[:2] - omega[:2]).max() > 10 * EQUIVALENT_POS_TOL  # the slide is there to compare
    for name, tol in (("omega", EQUIVALENT_POS_TOL), ("unit_xy", EQUIVALENT_POS_TOL), ("phi", EQUIVALENT_ANGLE_TOL),
                      ("gamma", EQUIVALENT_ANGLE_TOL), ("tilt", EQUIVALENT_ANGLE_TOL),
                      ("unit_velocity", EQUIVALENT_VEL_TOL), ("head_velocity", EQUIVALENT_VEL_TOL),
                      ("roll_rate", EQUIVALENT_VEL_TOL / 0.1)):
        assert np.abs(getattr(slope, name) - getattr(flat, name)).max() < tol, name


#: A snake whose lateral constraints lock its planar motion (smallest singular value of eq. (6)'s A far from 0)
#: stays where it was placed on the slope, held by the servos: what it may move is the joint servo's and the
#: soft contact's compliance under the slope's load, well under 1/30 of R; the constant arc (A singular: the
#: whole snake can slide along its own curve, its rollers turning) slides further than these bounds in 1 s.
REST_POS_TOL = 3e-3  # m
REST_HEADING_TOL = 5e-3  # rad
REST_PHI_TOL = 2e-3  # rad
#: Ground-frame tilt of a resting snake: a unit's axis tips by its rings' roller ripple and the contact
#: penetration (~0.1 deg on the flat floor), while the world tilt on the slope is several degrees.
REST_TILT_TOL = math.radians(0.5)


@pytest.mark.parametrize("deg", [5.0, -10.0])
def test_snake_at_rest_on_the_slope_reads_the_pose_it_was_placed_in(deg):
    omega = np.array([0.0, 0.0, math.pi])  # the paper's heading: units along x, the slope's climb
    zigzag = np.array([0.6, -0.6, 0.6, -0.6, 0.6, -0.6])
    arc = np.full(6, 0.5)
    moved = {}
    for name, phi in (("zigzag", zigzag), ("arc", arc)):
        backend = MujocoBackend(
            params=ModelParams(terrain=f"slope:{deg}"), control_dt=0.01, settings=MujocoSettings(settle_time=1.0)
        )
        backend.reset(PlanarState(omega, phi, np.zeros(6)))
        r = backend.readout
        moved[name] = (np.abs(r.omega[:2] - omega[:2]).max(), abs(r.omega[2] - omega[2]),
                       np.abs(r.phi - phi).max(), np.abs(r.tilt).max())
        if name == "zigzag":
            links = [backend.model.body(names.unit_body(i)).id for i in range(6)]
            world_axes = backend.data.xmat[links].reshape(-1, 3, 3)[:, :, 1]
            world_tilt = np.abs(np.arcsin(world_axes[:, 2])).max()
    pos, heading, phi_err, tilt = moved["zigzag"]
    assert pos < REST_POS_TOL and heading < REST_HEADING_TOL and phi_err < REST_PHI_TOL
    assert tilt < REST_TILT_TOL < world_tilt
    assert moved["arc"][1] > REST_HEADING_TOL  # the singular shape slides: the bounds can fail


# ------------------------------------------------------------------------------------------ steps, pegs
def test_steps_are_boxes_of_the_height_across_the_path():
    h = 0.02
    model, _ = build_model(ModelParams(terrain=f"steps:{h}"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for y in (-1.5, 0.0, 1.5):
        assert _ray_down(model, data, TERRAIN_X0 + 0.5 * STEP_LENGTH, y)[0] == pytest.approx(h, abs=GEOMETRY_TOL)
        assert _ray_down(model, data, TERRAIN_X0 + 1.5 * STEP_LENGTH, y)[0] == pytest.approx(0.0, abs=GEOMETRY_TOL)
        assert _ray_down(model, data, TERRAIN_X0 - 0.1, y)[0] == pytest.approx(0.0, abs=GEOMETRY_TOL)


def test_pegs_stand_on_the_grid_and_leave_the_start_clear():
    spacing = 0.3
    terrain = parse_terrain(f"pegs:{spacing}")
    params = ModelParams(terrain=terrain.spec)
    model, _ = build_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # a post at (x0, spacing / 2), its top at PEG_HEIGHT; the path y = 0 runs between rows
    z, geom = _ray_down(model, data, TERRAIN_X0, 0.5 * spacing)
    assert model.geom(geom).name.startswith("terrain")
    assert z == pytest.approx(PEG_HEIGHT, abs=GEOMETRY_TOL)
    assert _ray_down(model, data, TERRAIN_X0 + PEG_RADIUS + 1e-3, 0.5 * spacing)[0] == pytest.approx(0.0, abs=1e-9)
    assert _ray_down(model, data, TERRAIN_X0 + spacing, 0.0)[0] == pytest.approx(0.0, abs=GEOMETRY_TOL)
    # every paper start pose touches no post
    for name in ("fig9", "fig12"):
        sc = get_scenario(name)
        p = ModelParams(n_units=sc.geometry.n_units, terrain=terrain.spec)
        m, _ = build_model(p)
        d = mujoco.MjData(m)
        d.qpos[:] = qpos_for_planar_state(m, p, *sc.initial_state())
        mujoco.mj_forward(m, d)
        posts = {m.geom(names.terrain_part(i)).id for i in range(m.ngeom) if
                 mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, names.terrain_part(i)) >= 0}
        assert not any(int(g) in posts for c in d.contact[: d.ncon] for g in c.geom), name


def test_start_pose_is_lifted_clear_of_rough_ground():
    """qpos_for_planar_state on rough ground: no robot geom starts inside the terrain, and the snake is lifted
    only by the highest terrain under its footprint (it starts within that height + clearance of it)."""
    terrain = parse_terrain("rough:0.05:0.2:2")
    params = ModelParams(terrain=terrain.spec)
    model, _ = build_model(params)
    data = mujoco.MjData(model)
    omega, phi, gamma = get_scenario("fig9").initial_state()
    data.qpos[:] = qpos_for_planar_state(model, params, omega, phi, gamma)
    mujoco.mj_forward(model, data)
    world = [c for c in data.contact[: data.ncon] if 0 in (model.geom_bodyid[c.geom[0]], model.geom_bodyid[c.geom[1]])]
    assert all(c.dist >= 0.0 for c in world)
    lowest = min(data.geom(names.roller_geom(i, j)).xpos[2] - model.geom_rbound[model.geom(names.roller_geom(i, j)).id]
                 for i in range(params.n_units) for j in range(params.n_rollers))
    assert lowest < max_height_in(terrain, [-1.0, -1.0], [1.0, 1.0]) + 0.01  # not thrown into the air


def test_flat_and_horizontal_terrains_have_the_world_as_ground_frame():
    """Where the ground frame is the world's, the readout reads MjData as it is (snake.backends.mujoco_kernels'
    flat path): flat stays bit for bit the readout before terrain existed."""
    for spec in ("flat", "rough:0.01", "steps:0.01", "pegs:0.3"):
        R, origin = ground_frame(parse_terrain(spec))
        assert np.array_equal(R, np.eye(3)) and not origin.any(), spec
    R, _ = ground_frame(parse_terrain("slope:5"))
    assert not np.array_equal(R, np.eye(3))


def test_flat_terrain_builds_the_same_model_xml():
    assert build_model(ModelParams(terrain="flat"))[1].to_xml() == build_model(ModelParams())[1].to_xml()


# ------------------------------------------------------------------------------------------ command line
def test_kinematic_backend_with_terrain_is_one_line_and_exit_2(tmp_path, cli_in_process):
    """In this process (snake.cli.main): a refused run's exit status from a new interpreter is
    tests/test_robustness.py::test_unwritable_output_directory's."""
    done = cli_in_process("run", "fig9", "--backend", "both", "--terrain", "slope:5", "--out", str(tmp_path / "o"),
                  "--no-video")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "error: the kinematic backend models flat ground only; terrain 'slope:5' needs --backend mujoco"
    ]
    assert not (tmp_path / "o").exists()
    bad = cli_in_process("run", "fig9", "--backend", "mujoco", "--terrain", "slope:abc", "--out", str(tmp_path / "o"))
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "DEG" in bad.stderr


def test_mujoco_run_with_terrain_and_a_scenario_file_with_terrain(tmp_path, cli_in_process):
    import json

    done = cli_in_process("run", "fig9", "--backend", "mujoco", "--terrain", "rough:0.01", "--duration", "0.1",
                  "--no-video", "--quiet", "--out", str(tmp_path / "a"))
    assert done.returncode == 0, done.stderr
    config = json.loads((tmp_path / "a" / "config.json").read_text())
    assert config["model"]["terrain"] == "rough:0.01:0.2:0"
    from snake.run.runner import load_config

    assert load_config(tmp_path / "a")[1].terrain == "rough:0.01:0.2:0"
    scenario = tmp_path / "steps.toml"
    scenario.write_text('base = "fig9"\nduration = 0.1\n[model]\nterrain = "steps:0.01"\n')
    done = cli_in_process("run", str(scenario), "--backend", "mujoco", "--no-video", "--quiet", "--out",
                          str(tmp_path / "b"))
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "b" / "config.json").read_text())["model"]["terrain"] == "steps:0.01"


def test_sweep_varies_the_terrain():
    from snake.tools.sweep import build_point, expand_points, parse_spec

    spec = parse_spec({"base": "fig9", "backend": "mujoco", "duration": 0.1,
                       "grid": {"model": {"terrain": ["flat", "slope:5"]}}})
    points = expand_points(spec)
    assert [p["model.terrain"] for p in points] == ["flat", "slope:5"]
    assert [build_point(spec, p)[1].terrain for p in points] == ["flat", "slope:5"]
