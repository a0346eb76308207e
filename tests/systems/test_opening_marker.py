"""The Meshcat marker of the opening the drone heads for, on the door scene."""

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.openings import opening_ahead
from aira_drake.scene.loading import load_scene
from systems.viz.opening_marker import OPENING_PATH, OpeningMarker

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def door():
    scene = load_scene(REPO / "scenes" / "nlos_env4.yaml")
    return SceneGeometry.from_scene(scene), np.asarray(scene.emitters[0].position)


class _Recorder:
    """Stands in for Meshcat: keeps the last transform and visibility of each path."""

    def __init__(self):
        self.transforms, self.visible = {}, {}

    def SetObject(self, path, shape, rgba):
        pass

    def SetTransform(self, path, X, time_in_recording=0.0):
        self.transforms[path] = X.translation().copy()

    def SetProperty(self, path, name, value, time_in_recording=0.0):
        if name == "visible":
            self.visible[path] = value


@pytest.fixture
def meshcat():
    return _Recorder()


def marker_after_publish(meshcat, geometry, bulb, p_WB, yaw, v_H):
    state = np.zeros(13)
    state[0:4] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]  # w, x, y, z
    state[4:7] = p_WB
    builder = DiagramBuilder()
    marker = builder.AddSystem(OpeningMarker(meshcat, geometry, [bulb]))
    state_source = builder.AddSystem(ConstantVectorSource(state))
    setpoint_source = builder.AddSystem(ConstantVectorSource([*v_H, 0.0, 0.0]))
    builder.Connect(state_source.get_output_port(), marker.get_drone_state_input_port())
    builder.Connect(setpoint_source.get_output_port(), marker.get_setpoint_input_port())
    Simulator(builder.Build()).Initialize()  # the initialization publish draws it
    return marker


def test_marker_stands_where_the_heading_meets_the_doors_line_of_sight(meshcat, door):
    geometry, bulb = door
    # Facing north-west (yaw 135 deg) and flying forward in H: heading (-1, 1) in W.
    p = np.array([7.5, 1.0, 1.1])
    marker_after_publish(meshcat, geometry, bulb, p, math.radians(135.0), [0.5, 0.0])
    expected = opening_ahead(geometry, [bulb], p, [-1.0, 1.0, 0.0]).point_W
    assert expected is not None
    assert 4.95 < expected[0] < 7.5  # in room B, before the door
    np.testing.assert_allclose(meshcat.transforms[f"{OPENING_PATH}/disc"], expected,
                               atol=1e-9)
    np.testing.assert_allclose(meshcat.transforms[f"{OPENING_PATH}/line"], p, atol=1e-12)
    assert meshcat.visible[OPENING_PATH] is True


def test_no_marker_while_hovering_or_facing_a_blank_wall(meshcat, door):
    geometry, bulb = door
    marker_after_publish(meshcat, geometry, bulb, [7.5, 1.0, 1.1], 0.0, [0.0, 0.0])
    assert meshcat.visible[OPENING_PATH] is False  # hovering
    assert f"{OPENING_PATH}/disc" not in meshcat.transforms
    marker_after_publish(meshcat, geometry, bulb, [7.5, 1.0, 1.1], math.pi,
                         [0.5, 0.0])  # west, into the wall beside the door
    assert meshcat.visible[OPENING_PATH] is False
    assert f"{OPENING_PATH}/disc" not in meshcat.transforms
