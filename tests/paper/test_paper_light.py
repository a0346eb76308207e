"""Light-only paper figures (aira_drake.evaluation.paper.light) against closed forms."""

import math

import numpy as np
import pytest

from aira_drake.evaluation.paper import light as pl
from aira_drake.evaluation.paper.grids import REPO_ROOT
from aira_drake.scene.loading import load_scene


@pytest.fixture(scope="module")
def field():
    return pl.FreeField.from_scene(load_scene(REPO_ROOT / "scenes" / "los_hall.yaml"))


def test_best_tilt_is_the_elevation_of_the_bulb(field):
    # A cosine PD reads most when it faces the point source: tilt = atan(h / r).
    d = np.array([0.2, 0.5, 1.0, 2.0, 5.0])
    best = pl.best_tilt_rad(field, d, 1.0, tilt_step_deg=0.1)
    h = 1.0 - field.source_height_m()
    np.testing.assert_allclose(np.degrees(best), np.degrees(np.arctan(h / d)), atol=0.1)


def test_tilt_sweep_reading_follows_cos_of_the_aim_error(field):
    tilts = np.radians([0.0, 30.0, 60.0, 90.0])
    v = pl.tilt_sweep(field, [1.0], 1.0, tilts)[0] - field.pd.dark_output_v
    elevation = math.atan2(1.0 - field.source_height_m(), 1.0)
    np.testing.assert_allclose(v / v.max(), np.cos(tilts - elevation) / np.cos(
        tilts - elevation).max(), rtol=1e-9)


def test_tilt_crossovers_on_a_synthetic_curve():
    d = np.array([0.1, 0.5, 1.0, 1.5, 2.0, 3.0])
    best = np.radians([90.0, 87.0, 60.0, 10.0, 4.0, 2.0])
    assert pl.tilt_crossovers_m(d, best) == (2.0, 0.5)
    assert pl.tilt_crossovers_m(d, np.radians([50.0] * 6)) == (None, None)


def test_accurate_band_is_the_longest_run():
    d = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0]
    rms = np.radians([20, 5, 5, 5, 30, 5])
    assert pl.accurate_band_m(d, rms, math.radians(10)) == (0.2, 1.0)
    assert pl.accurate_band_m(d, np.radians([30] * 6), math.radians(10)) == (None, None)


def test_yaw_sweep_side_facing_finds_the_station_downward_loses_it_far(field):
    rng = np.random.default_rng(1)
    side = pl.yaw_direction_errors(field, [2.0], 1.2, 0.0, 100, 10, rng)
    down = pl.yaw_direction_errors(field, [30.0], 1.2, 0.5 * math.pi, 100, 10, rng)
    assert np.sqrt(np.mean(side**2)) < math.radians(3.0)
    assert np.sqrt(np.mean(down**2)) > math.radians(30.0)


def test_arpd_direction_field_points_at_the_station(field):
    pts = np.array([[0.5, 0.0], [0.0, -0.7], [-0.4, 0.4]])
    dirs, err = pl.arpd_direction_field(field, "arpd6", pts, 1.0, 3, 5,
                                        np.random.default_rng(0))
    assert np.all(err < math.radians(5.0))
    np.testing.assert_allclose(dirs[0, 0], [-1.0, 0.0], atol=0.1)
