"""Meshcat drawings of the reflected light and the line-of-sight jumps."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat

from aira_drake.scene.schema import Box, Room, Scene
from systems.viz.light_display import (JUMPS_PATH, LIGHT_MAP_PATH, ShowLosJumps,
                                   ShowReflectedLight, log_colors, reflected_light_grid)


class RadialField:
    """A stand-in ReflectionModel: two bounce orders of 1 / (1 + r^2) around (1, 1)."""

    def reflected_irradiance(self, points, normals):
        r2 = ((np.asarray(points)[:, :2] - 1.0) ** 2).sum(axis=1)
        return np.vstack([0.75 / (1 + r2), 0.25 / (1 + r2)])


SCENE = Scene(room=Room(min=[0, 0, 0], max=[4, 2, 3]),
              boxes=[Box(center=[3.5, 1.0, 1.0], size=[1.0, 1.0, 2.0])])


def test_grid_sums_the_bounce_orders_and_blanks_obstacles():
    xs, ys, E, free = reflected_light_grid(SCENE, RadialField(), 1.1, cell_m=0.5)
    assert E.shape == (len(ys), len(xs)) == (4, 8)
    j, i = np.argmin(np.abs(ys - 1.25)), np.argmin(np.abs(xs - 1.25))
    assert E[j, i] == np.float64(1.0 / (1 + 2 * 0.25**2))  # both orders summed
    assert not free[np.argmin(np.abs(ys - 1.25)), np.argmin(np.abs(xs - 3.25))]
    assert E[~free].max() == 0.0


def test_log_colors_span_viridis_and_grey_out_obstacles():
    E = np.array([[1.0, 1e-3, 1e-6], [0.5, 0.0, 1.0]])
    free = np.array([[True, True, True], [True, True, False]])
    rgb = log_colors(E, free)
    assert np.allclose(rgb[0, 0], [0.993248, 0.906157, 0.143936], atol=1e-3)  # viridis top
    assert np.allclose(rgb[0, 1], [0.267004, 0.004874, 0.329415], atol=1e-3)  # 3 decades
    assert np.allclose(rgb[0, 2], rgb[0, 1])  # clipped below three decades
    assert np.allclose(rgb[1, 2], 0.2)


def test_show_draws_the_map_and_the_jump_markers():
    meshcat = Meshcat()
    ShowReflectedLight(meshcat, SCENE, RadialField(), height_m=1.1, cell_m=0.5)
    ShowLosJumps(meshcat, [[1.0, 1.0, 1.1], [2.0, 1.0, 1.1]])
    assert meshcat.HasPath(LIGHT_MAP_PATH)
    assert meshcat.HasPath(f"{JUMPS_PATH}/0") and meshcat.HasPath(f"{JUMPS_PATH}/1")
    assert not meshcat.HasPath(f"{JUMPS_PATH}/2")


class _CallRecorder:
    """Stands in for Meshcat: records what is drawn and when."""

    def __init__(self):
        self.properties = []

    def SetObject(self, path, shape, rgba):
        pass

    def SetTransform(self, path, X):
        pass

    def SetProperty(self, path, name, value, time_in_recording):
        self.properties.append((path, name, value, time_in_recording))


def test_jump_markers_appear_at_their_detection_times():
    recorder = _CallRecorder()
    ShowLosJumps(recorder, [[1.0, 1.0, 1.1], [2.0, 1.0, 1.1]], times_s=[12.5, 30.0])
    assert recorder.properties == [
        (f"{JUMPS_PATH}/0", "visible", False, 0.0), (f"{JUMPS_PATH}/0", "visible", True, 12.5),
        (f"{JUMPS_PATH}/1", "visible", False, 0.0), (f"{JUMPS_PATH}/1", "visible", True, 30.0)]
    with pytest.raises(ValueError, match="2 jump points but 1 times"):
        ShowLosJumps(recorder, [[1.0, 1.0, 1.1], [2.0, 1.0, 1.1]], times_s=[1.0])
