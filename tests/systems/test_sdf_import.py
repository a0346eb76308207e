"""Gazebo worlds as scenes (systems/plant/sdf_world.py, scripts/import_sdf.py): each shape
in its place, the floor found, what is not converted reported, and an imported world
flown."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pydrake
import pytest

from aira_drake.scenario import Scenario
from aira_drake.scene.loading import load_scene
from aira_drake.typed_yaml import SceneError
from systems.plant.sdf_world import FLOOR_SINK_M, import_sdf, write_scene
from systems.run.episode_runner import run_episode

REPO = Path(__file__).resolve().parents[2]
SMALL_WORLD = REPO / "tests" / "scenes" / "sdf" / "small_world.sdf"
# Drake's own quadrotor example world, shipped in the drake wheel: a walled room with a
# slalom of three walls, built as one static model on a floor slab at z = -1.5 m.
WAREHOUSE = (Path(pydrake.__file__).parent / "share" / "drake" / "examples" / "quadrotor"
             / "warehouse.sdf")


@pytest.fixture(scope="module")
def small_scene(tmp_path_factory):
    imported = import_sdf(SMALL_WORLD, station_xy=[0.0, 1.0],
                          model_reflectance={"obstacles": 0.7})
    out = tmp_path_factory.mktemp("small") / "small.yaml"
    return imported, write_scene(imported, out)


def test_each_shape_of_the_world_lands_in_its_place(small_scene):
    imported, out = small_scene
    scene = load_scene(out)
    # The crate: upright, turned 30 deg about z, standing on the floor (sunk 5 cm).
    (crate,) = scene.boxes
    assert crate.yaw_deg == pytest.approx(30.0) and crate.reflectance == 0.7
    assert crate.size == pytest.approx([1.0, 0.5, 1.0 + FLOOR_SINK_M])
    assert crate.center[2] - crate.size[2] / 2 == pytest.approx(-FLOOR_SINK_M)
    assert {m.name.split("/")[1] for m in scene.meshes} == {"ramp", "pillar", "ball"}
    files = {m["name"].split("/")[1]: m["file"] for m in imported.scene["meshes"]}

    def bounds(name):  # tilted box, cylinder, sphere, as written
        return imported.meshes[files[name]].bounds

    # The ramp: a 1 x 1 x 0.2 m box rolled 20 deg about x at (-2, 1, 0.4).
    roll = math.radians(20.0)
    half_z = 0.5 * (1.0 * math.sin(roll) + 0.2 * math.cos(roll))
    np.testing.assert_allclose(bounds("ramp")[:, 2], [0.4 - half_z, 0.4 + half_z], atol=1e-9)
    np.testing.assert_allclose(bounds("pillar"), [[-0.2, -2.2, 0.0], [0.2, -1.8, 3.0]],
                               atol=1e-9)
    np.testing.assert_allclose(bounds("ball"), [[-2.3, -2.3, 0.7], [-1.7, -1.7, 1.3]],
                               atol=1e-9)
    # The tessellations hold the shapes' areas within the comment's 0.5 %.
    ball, pillar = imported.meshes[files["ball"]], imported.meshes[files["pillar"]]
    assert ball.area / (4 * math.pi * 0.3**2) == pytest.approx(1.0, abs=0.005)
    assert pillar.area / (2 * math.pi * 0.2 * (3.0 + 0.2)) == pytest.approx(1.0, abs=0.005)
    assert scene.station.position == [0.0, 1.0, 0.10]
    assert scene.room.reflectance.walls == 0.0 and scene.room.reflectance.floor == 0.3


def test_what_is_not_converted_is_reported_not_dropped(small_scene):
    imported, out = small_scene
    notes = "\n".join(imported.notes)
    assert "1 <light>" in notes and "--station" in notes
    assert "1 <plugin>" in notes
    assert "'cart' moves" in notes
    assert "ground plane -> the floor" in notes
    assert out.read_text().count("# left out:") == 3  # the file says so too


def test_the_warehouse_floor_slab_becomes_the_floor_and_its_walls_boxes(tmp_path):
    imported = import_sdf(WAREHOUSE, station_xy=[7.5, 0.0])
    scene = load_scene(write_scene(imported, tmp_path / "warehouse.yaml"))
    assert len(scene.boxes) == 7  # 8 links less the slab
    assert "the slab under everything -> the floor" in "\n".join(imported.notes)
    # Its walls stood on the slab's top at z = -1.5 m, 3 m high: now 0 .. 3 m.
    tops = {round(b.center[2] + b.size[2] / 2, 9) for b in scene.boxes}
    assert tops == {3.0}


def test_an_imported_world_is_flown(tmp_path):
    out = write_scene(import_sdf(WAREHOUSE, station_xy=[7.5, 0.0]), tmp_path / "w.yaml")
    # Direct light only: the import is under test here, not the transport, and a new
    # scene's reflections would be a cold build of a minute or two.
    result = run_episode(Scenario(scene_file=str(out), start=[7.0, -1.4, 1.1], seed=1,
                                  reflection_bounces=0))
    assert result.outcome == "landed", result.summary_line()
    assert result.landing_error_m < 0.10


def test_bad_input_is_one_line_and_nothing_is_overwritten(tmp_path):
    with pytest.raises(SceneError, match="file not found"):
        import_sdf(tmp_path / "none.sdf")
    broken = tmp_path / "broken.sdf"
    broken.write_text("<sdf version='1.9'><world name='w'><model name='m'>")
    with pytest.raises(SceneError, match="Drake's SDFormat parser cannot read it"):
        import_sdf(broken)
    with pytest.raises(ValueError, match="model_reflectance names models"):
        import_sdf(SMALL_WORLD, model_reflectance={"no_such_model": 0.5})
    # A station inside a wall: the scene's own check refuses it, and nothing is left.
    with pytest.raises(SceneError, match="inside obstacle"):
        write_scene(import_sdf(WAREHOUSE, station_xy=[1.75, 0.5]), tmp_path / "in_wall.yaml")
    assert not (tmp_path / "in_wall.yaml").exists()
    mine = tmp_path / "mine.yaml"
    mine.write_text("my own scene\n")
    run = subprocess.run([sys.executable, str(REPO / "scripts" / "import_sdf.py"),
                          str(WAREHOUSE), "--out", str(mine)], capture_output=True, text=True)
    assert run.returncode == 2 and "exists" in run.stderr and "Traceback" not in run.stderr
    assert mine.read_text() == "my own scene\n"
