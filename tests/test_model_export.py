"""models/ and docs/model.md are the builder's output: committed files equal it, the scene files compile to
the in-memory model, the docs tables match the compiled model, and the picture renders."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from snake.model import names
from snake.model.builder import build_model
from snake.tools.export import (
    EXPORTED_MODELS,
    PAPER_MODELS,
    export_models,
    generated_block,
    robot_filename,
    robot_xml,
    scene_filename,
    scene_xml,
)

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
DOCS = ROOT / "docs" / "model.md"
# MuJoCo's XML writer prints 6 significant digits: a value x is written with error <= 5e-6 |x|, and the
# model's values are O(1) or smaller (m, rad, kg). Derived quantities (invweight0, acc0) inherit the same
# relative error.
XML_RTOL = 1e-5
XML_ATOL = 1e-5
_PARAM_IDS = [f"n{p.n_units}-{p.geometry}" for p in EXPORTED_MODELS]


@pytest.mark.parametrize("params", EXPORTED_MODELS, ids=_PARAM_IDS)
def test_committed_model_files_equal_builder_output(params):
    assert (MODELS / robot_filename(params)).read_text() == robot_xml(params)
    assert (MODELS / scene_filename(params)).read_text() == scene_xml(params)


@pytest.mark.parametrize("params", EXPORTED_MODELS, ids=_PARAM_IDS)
def test_scene_file_includes_robot_and_compiles_to_the_builders_model(params):
    text = (MODELS / scene_filename(params)).read_text()
    assert f'<include file="{robot_filename(params)}"/>' in text
    from_file = mujoco.MjModel.from_xml_path(str(MODELS / scene_filename(params)))
    built, _ = build_model(params)
    compared = 0
    for attr in dir(built):
        if attr.startswith(("_", "name_")) or attr in ("names", "text_data", "paths"):
            continue
        a = getattr(built, attr)
        if not isinstance(a, np.ndarray) or a.dtype.kind not in "fiub":
            continue
        b = getattr(from_file, attr)
        assert a.shape == b.shape, attr
        np.testing.assert_allclose(b, a, rtol=XML_RTOL, atol=XML_ATOL, err_msg=attr)
        compared += 1
    assert compared > 100
    assert from_file.camera(names.TRACK_CAMERA).id >= 0


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """One export_models into a new folder (its docs/model.md created with just the generated block): (folder,
    written paths). Shared: the docs tables cost ~15 s each (the bend range by search)."""
    root = tmp_path_factory.mktemp("export")
    return root, export_models(root / "models", docs_path=root / "docs" / "model.md")


def test_export_is_deterministic_and_writes_the_documented_files(exported):
    tmp_path, first = exported
    docs = tmp_path / "docs" / "model.md"
    content = {p: p.read_bytes() for p in first}
    second = export_models(tmp_path / "models", docs_path=docs)
    assert first == second
    assert {p: p.read_bytes() for p in second} == content
    assert sorted(p.name for p in first) == sorted(
        ["omnisnake7.xml", "scene7.xml", "omnisnake10.xml", "scene10.xml", "model.md", "logs.md"]
        + ["omnisnake7_clear.xml", "scene7_clear.xml", "omnisnake10_clear.xml", "scene10_clear.xml"]
    )
    for p in EXPORTED_MODELS:
        assert (tmp_path / "models" / robot_filename(p)).read_text() == (
            MODELS / robot_filename(p)
        ).read_text()


def test_docs_tables_are_generated_from_the_compiled_model(exported):
    """The committed block is the generator's (snake.tools.export.docs_tables of the paper's model, which
    export_models wrote between the markers of a new docs file)."""
    tmp_path, _ = exported
    assert generated_block(DOCS.read_text()) == generated_block((tmp_path / "docs" / "model.md").read_text())


def test_docs_joint_table_lists_every_non_roller_joint_with_its_range():
    """Independent of the generator's formatting: each robot joint of the compiled model has a row naming it,
    and its range row says 'unlimited' exactly for the roll and free joints."""
    params = PAPER_MODELS[0]
    model, _ = build_model(params)
    rows = {
        line.split("|")[1].strip(): line
        for line in generated_block(DOCS.read_text()).splitlines()
        if line.startswith("| ")
    }
    for i in range(params.n_units):
        roll, pitch, yaw = names.unit_joints(i)
        assert "unlimited" in rows[roll]
        assert "-pi/2 .. 2pi/3" in rows[pitch] and model.joint(pitch).limited[0]
        assert "-pi/2 .. pi/2" in rows[yaw]
        for k in range(3):
            assert names.actuator(i, k) in rows
    n_roller_joints = params.n_units * params.n_rollers
    assert any(line.startswith(f"| {n_roller_joints} x") for line in rows.values())


@pytest.mark.render
def test_scene_renders_from_both_cameras(tmp_path):
    """Render in a subprocess (MUJOCO_GL must be set before mujoco is imported); skip without EGL."""
    script = (
        "import sys, numpy as np, mujoco\n"
        "m = mujoco.MjModel.from_xml_path(sys.argv[1]); d = mujoco.MjData(m); mujoco.mj_forward(m, d)\n"
        "try:\n"
        "    r = mujoco.Renderer(m, width=160, height=120)\n"
        "except Exception as e:\n"
        "    print('NOGL', e); sys.exit(3)\n"
        "for cam in ('track', 'top'):\n"
        "    r.update_scene(d, camera=cam); img = r.render()\n"
        "    assert img.shape == (120, 160, 3) and img.std() > 5, (cam, img.std())\n"
        "r.close(); print('OK')\n"
    )
    env = dict(os.environ, MUJOCO_GL="egl")
    res = subprocess.run(
        [sys.executable, "-c", script, str(MODELS / scene_filename(PAPER_MODELS[0]))],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    if res.returncode == 3:
        pytest.skip(f"no OpenGL context: {res.stdout.strip()}")
    assert res.returncode == 0 and "OK" in res.stdout, res.stdout + res.stderr
    for name in ("scene7.png", "scene7_clear.png"):
        assert (MODELS / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("params", EXPORTED_MODELS, ids=_PARAM_IDS)
def test_committed_files_store_the_collision_free_range_of_their_geometry(params):
    from snake.model.bend_range import collision_free_range, stored_range

    stored = stored_range(mujoco.MjModel.from_xml_path(str(MODELS / scene_filename(params))))
    expected = collision_free_range(params)
    for field, value in expected.as_dict().items():
        assert getattr(stored, field) == pytest.approx(value, rel=XML_RTOL), field
