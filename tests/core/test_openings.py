"""The opening ahead of a heading, on the door scene (nlos_env4)."""

from pathlib import Path

import numpy as np
import pytest

from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.openings import opening_ahead
from aira_drake.scene.loading import load_scene

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def door_scene():
    scene = load_scene(REPO / "scenes" / "nlos_env4.yaml")
    return SceneGeometry.from_scene(scene), np.asarray(scene.emitters[0].position)


def test_heading_for_the_door_finds_the_edge_of_its_line_of_sight_wedge(door_scene):
    geometry, bulb = door_scene
    # From the south start (7.5, 1.0) towards the door's centre (5.0, 3.0): the bulb at
    # (2.5, 3.0) comes into sight where the path crosses the line from the bulb past
    # the door's south jamb on the wall's east face, (5.05, 2.545).
    origin, heading = np.array([7.5, 1.0, 1.1]), np.array([-2.5, 2.0, 0.0])
    ahead = opening_ahead(geometry, [bulb], origin, heading)
    assert not ahead.in_sight_now
    u = heading / np.linalg.norm(heading)
    slope = (2.545 - 3.0) / (5.05 - 2.5)  # dy/dx of the wedge's south edge
    # origin_y + s u_y = 3 + slope (origin_x + s u_x - 2.5), solved for s:
    s_edge = (3.0 + slope * (origin[0] - 2.5) - origin[1]) / (u[1] - slope * u[0])
    assert s_edge <= ahead.distance_m <= s_edge + 0.05  # within one path sample
    np.testing.assert_allclose(ahead.point_W, origin + ahead.distance_m * u, atol=1e-9)
    assert ahead.path_end_W[0] < 4.95  # the path goes on through the door into room A


def test_a_heading_at_the_wall_beside_the_door_finds_nothing(door_scene):
    geometry, bulb = door_scene
    ahead = opening_ahead(geometry, [bulb], [7.5, 1.0, 1.1], [-1.0, 0.0, 0.0])
    assert ahead.point_W is None and ahead.distance_m == np.inf
    assert ahead.path_end_W[0] == pytest.approx(5.05, abs=1e-6)  # the wall's east face


def test_in_sight_already_and_bad_headings(door_scene):
    geometry, bulb = door_scene
    ahead = opening_ahead(geometry, [bulb], [3.5, 3.0, 1.1], [1.0, 0.0, 0.3])
    assert ahead.in_sight_now and ahead.distance_m == 0.0
    with pytest.raises(ValueError, match="horizontal"):
        opening_ahead(geometry, [bulb], [3.5, 3.0, 1.1], [0.0, 0.0, 1.0])
