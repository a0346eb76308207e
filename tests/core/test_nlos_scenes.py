"""The paper's five NLOS environments (scenes/nlos_env1.yaml .. nlos_env5.yaml).

Geometry checks with the same SceneGeometry the optics and collisions use: starts in
free space and out of direct sight of the bulb, the station in free space, the
openings where the layouts say they are, and which starts a single reflection can
reach (all but env3's).
"""

import dataclasses
import math
from pathlib import Path

import fcl
import numpy as np
import pytest

from aira_drake.vehicle import airframe as vehicle
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.loading import load_scene
from aira_drake.scene.placement import point_inside_box, start_pose

SCENES = Path(__file__).resolve().parents[2] / "scenes"
ENVS = [1, 2, 3, 4, 5]
# Named starts that the layout says do see the bulb.
IN_SIGHT = {4: {"front_of_door"}}
FREE_SPACE_M = 0.3  # m, least clearance of a start from walls and obstacles


@pytest.fixture(scope="module")
def loaded():
    out = {}
    for k in ENVS:
        scene = load_scene(SCENES / f"nlos_env{k}.yaml")
        out[k] = (scene, SceneGeometry.from_scene(scene))
    return out


def bulb_position(scene) -> np.ndarray:
    (bulb,) = scene.emitters
    return np.asarray(bulb.position, float)


def pose(p_W) -> np.ndarray:
    X = np.eye(4)
    X[:3, 3] = p_W
    return X


def surface_points(geometry: SceneGeometry, n: int, rng: np.random.Generator):
    """n points spread uniformly by area over the optical surfaces, 1 mm in front."""
    mesh = geometry.mesh
    area = mesh.area_faces
    tri = rng.choice(len(area), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    outside = u + v > 1.0
    u[outside], v[outside] = 1.0 - u[outside], 1.0 - v[outside]
    corners = mesh.triangles[tri]
    p = (corners[:, 0] + u[:, None] * (corners[:, 1] - corners[:, 0])
         + v[:, None] * (corners[:, 2] - corners[:, 0]))
    return p + 1e-3 * mesh.face_normals[tri]


def single_bounce_points(geometry, bulb, p_W, points) -> int:
    """How many surface points both the bulb and p_W see directly."""
    lit = ~geometry.occluded(np.broadcast_to(bulb, points.shape), points)
    seen = ~geometry.occluded(np.broadcast_to(p_W, points.shape), points)
    return int(np.count_nonzero(lit & seen))


@pytest.mark.parametrize("k", ENVS)
def test_scene_loads_and_documents_itself(loaded, k):
    scene, geometry = loaded[k]
    assert f"NLOS env {k}" in scene.description
    for name in scene.starts:
        assert name in scene.description  # every named start is described
    r = scene.room.reflectance
    assert (r.floor, r.walls, r.ceiling) == (0.3, 0.6, 0.8)  # ordinary indoor values
    assert scene.boxes and len(scene.emitters) == 1 and scene.station is not None
    assert len(scene.starts) >= 3
    assert geometry.mesh.faces.shape[0] > 0


@pytest.mark.parametrize("k", ENVS)
def test_starts_are_in_free_space_and_out_of_sight_of_the_bulb(loaded, k):
    scene, geometry = loaded[k]
    bulb = bulb_position(scene)
    for vehicle_name in ("palm", "mini2"):
        drone = fcl.Box(*vehicle.vehicle_params(vehicle_name).collision_box_m)
        for name in scene.starts:
            p_W, yaw = start_pose(scene, name)
            X = pose(p_W)
            X[:3, :3] = np.array([[math.cos(yaw), -math.sin(yaw), 0],
                                  [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
            assert np.all(p_W > scene.room.min) and np.all(p_W < scene.room.max)
            assert not any(point_inside_box(b, p_W) for b in scene.boxes), name
            clearance, _ = geometry.clearance(drone, X)
            assert clearance > FREE_SPACE_M, (name, vehicle_name, clearance)
    for name in scene.starts:
        p_W, _ = start_pose(scene, name)
        occluded = bool(geometry.occluded(p_W, bulb)[0])
        assert occluded == (name not in IN_SIGHT.get(k, set())), name


@pytest.mark.parametrize("k", ENVS)
def test_station_is_in_free_space_and_open_above(loaded, k):
    scene, _ = loaded[k]
    st = scene.station
    bulb = bulb_position(scene)
    assert bulb[:2] == pytest.approx(st.position[:2]) and bulb[2] < st.position[2]
    for box in scene.boxes:
        assert not point_inside_box(box, bulb)
        assert not point_inside_box(box, st.position)
    # A column over the pad's footprint, 0.6 .. 1.6 m up, keeps its distance from every
    # wall and obstacle (the glass is left out of this geometry: it would touch it).
    geometry = SceneGeometry.from_scene(dataclasses.replace(scene, station=None))
    probe = fcl.Box(st.pad_size[0], st.pad_size[1], 1.0)
    clearance, _ = geometry.clearance(probe, pose([*st.position[:2], 1.1]))
    assert clearance > 0.5
    assert not geometry.occluded(bulb, bulb + [0.0, 0.0, 1.5])[0]


def test_env1_start_points_grow_in_distance_and_p5_lies_beyond_15_feet(loaded):
    scene, _ = loaded[1]
    station_xy = np.asarray(scene.station.position[:2])
    d = [np.linalg.norm(start_pose(scene, f"p{i}")[0][:2] - station_xy) for i in range(1, 6)]
    assert np.all(np.diff(d) > 0)
    assert d[4] > 15 * 0.3048  # the paper's "further than 15 feet"
    assert d[0] < 2.5  # point 1: "closer to the landing station"


def test_env4_door_opening_matches_its_width_and_height(loaded):
    scene, geometry = loaded[4]
    bulb = bulb_position(scene)  # (2.5, 3.0, 0.05); wall x = 4.95 .. 5.05, door 0.91 m
    p_front, _ = start_pose(scene, "front_of_door")
    assert not geometry.occluded(p_front, bulb)[0]
    # Points on x = 6 m, 1 m high, see the bulb through the door while the segment
    # stays within the door's half-width at the wall's far face (x = 5.05 m):
    # |y - 3| < 0.455 * (6 - 2.5) / (5.05 - 2.5) = 0.6245 m.
    half = 0.455 * 3.5 / 2.55
    ys = 3.0 + np.linspace(-1.0, 1.0, 401)
    points = np.stack([np.full_like(ys, 6.0), ys, np.full_like(ys, 1.0)], axis=1)
    visible = ~geometry.occluded(np.broadcast_to(bulb, points.shape), points)
    seen = np.abs(ys[visible] - 3.0)
    assert seen.max() == pytest.approx(half, abs=0.006)
    assert np.all(visible[np.abs(ys - 3.0) < half - 0.006])
    # ... and below the 2.03 m lintel: on the door axis at x = 6 m up to
    # z = 0.05 + (2.03 - 0.05) * 3.5 / 2.55 = 2.768 m.
    top = 0.05 + 1.98 * 3.5 / 2.55
    assert not geometry.occluded([6.0, 3.0, top - 0.02], bulb)[0]
    assert geometry.occluded([6.0, 3.0, top + 0.02], bulb)[0]


def test_env5_bulb_comes_into_view_past_the_corner(loaded):
    scene, geometry = loaded[5]
    bulb = bulb_position(scene)  # (6.25, 4.5); inner corner (5.5, 1.5)
    # Along leg 1's centre line (y = 0.75), the line through the corner reaches it at
    # x = 6.25 - 0.75 * (4.5 - 0.75) / (4.5 - 1.5) = 5.3125 m.
    assert geometry.occluded([5.28, 0.75, 0.05], bulb)[0]
    assert not geometry.occluded([5.35, 0.75, 0.05], bulb)[0]


@pytest.mark.parametrize("k", ENVS)
def test_single_reflections_reach_every_start_except_in_env3(loaded, k):
    # env3 is the paper's "completely non line of sight" case: no surface point that
    # the bulb sees is seen from any start. Elsewhere every start sees lit surfaces (the
    # pseudo-sources the paper's NLOS guidance follows). 60000 points: ~4 cm apart.
    scene, geometry = loaded[k]
    bulb = bulb_position(scene)
    points = surface_points(geometry, 60000, np.random.default_rng(k))
    for name in scene.starts:
        p_W, _ = start_pose(scene, name)
        n = single_bounce_points(geometry, bulb, p_W, points)
        if k == 3:
            assert n == 0, name
        else:
            assert n > 600, (name, n)  # more than 1 % of the surface samples


def test_env3_sample_finds_the_lit_band_it_documents(loaded):
    # The single-bounce test above can fail: the lit channel floor is visible from the
    # band north-east of the exit gap that the description names.
    scene, geometry = loaded[3]
    points = surface_points(geometry, 60000, np.random.default_rng(3))
    assert single_bounce_points(geometry, bulb_position(scene), [6.5, 3.5, 1.1], points) > 0
