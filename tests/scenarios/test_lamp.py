"""A high-powered incandescent lamp next to the pad (scenes/los_hall_lamp.yaml).

Paper ("External Light Sources"): the lamp changes the light field at 1.1 m, and the
filters remove "almost completely" its impact. What the spectra give instead: the
default stack cuts the lamp's share of the signal 6.6x against the bulb's, but a bare
100 W lamp 0.8 m away still out-shines the bulb at 1.1 m over the pad. The shares over
the pad are of the direct light; the episodes fly with the scenario default's diffuse
reflections (3 bounces) of both sources.
"""

from pathlib import Path

import numpy as np
import pytest

from aira_drake.light import emitters as emitters_lib
from aira_drake.light import spectra
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scenario import Scenario
from aira_drake.scene.loading import load_scene
from aira_drake.scene.placement import start_pose
from aira_drake.light.direct import direct_irradiance
from systems.run.episode_runner import run_episode

REPO = Path(__file__).resolve().parents[2]
LAMP_HALL = REPO / "scenes" / "los_hall_lamp.yaml"


@pytest.fixture(scope="module")
def hall():
    scene = load_scene(LAMP_HALL)
    return scene, SceneGeometry.from_scene(scene), emitters_lib.emitters_from_scene(scene)


def _shares_over_pad(hall, filters, height_m):
    """(lamp / bulb effective irradiance) on downward photodiodes within 0.25 m of the
    pad centre, at height_m."""
    scene, geometry, sources = hall
    xy = np.stack(np.meshgrid(np.linspace(-0.25, 0.25, 11), np.linspace(-0.25, 0.25, 11)),
                  -1).reshape(-1, 2)
    p = np.column_stack([xy, np.full(len(xy), height_m)])
    n = np.tile([0.0, 0.0, -1.0], (len(p), 1))
    w = spectra.emitter_weights(scene.emitters, filters)
    bulb = w[0] * direct_irradiance(geometry, sources[:1], p, n)
    lamp = w[1] * direct_irradiance(geometry, sources[1:], p, n)
    return lamp / bulb


def test_filters_cut_the_lamps_share_by_the_spectral_ratio(hall):
    bare = _shares_over_pad(hall, [], 1.1)
    filtered = _shares_over_pad(hall, spectra.default_filter_stack(), 1.1)
    # Same geometry: the ratio of shares is the ratio of the spectral weights alone.
    scene = hall[0]
    w_bare = spectra.emitter_weights(scene.emitters, [])
    w_filt = spectra.emitter_weights(scene.emitters, spectra.default_filter_stack())
    expected = (w_bare[1] / w_bare[0]) / (w_filt[1] / w_filt[0])
    np.testing.assert_allclose(bare / filtered, expected, rtol=1e-12)
    assert expected > 6.0
    # Without filters the lamp swamps the bulb over the pad at the paper's 1.1 m ...
    assert bare.max() > 5.0
    # ... and behind them it still rivals it: not the paper's "almost removed".
    assert 0.5 < filtered.max() < 2.0


def test_aira_lands_beside_the_lamp_with_filters_and_not_without():
    start, yaw = start_pose(load_scene(LAMP_HALL), "three_m")
    kwargs = dict(scene_file=str(LAMP_HALL), start=list(start), start_yaw_deg=yaw, seed=1,
                  duration_s=60.0)
    filtered = run_episode(Scenario(**kwargs))
    assert filtered.outcome == "landed", filtered.summary_line()
    assert filtered.landing_error_m < 0.10
    bare = run_episode(Scenario(filters=[], **kwargs))
    # Bare photodiodes: the lamp's slope over the pad pulls the array's equal-readings
    # point towards it. On direct light only the drone hovered until the time ran out.
    # With the hall's reflections (issue 11's transport, on by default) the walls'
    # light evens the field out, and it comes down on the pad's edge instead: 6.7-8.2 cm
    # off centre over seeds 1-3, against 0.4-1.5 cm filtered.
    assert bare.outcome != "landed" or bare.landing_error_m > 4 * max(
        filtered.landing_error_m, 0.01), (filtered.summary_line(), bare.summary_line())


def test_even_filtered_a_drone_approaching_over_the_lamp_is_captured_by_it():
    scene = load_scene(LAMP_HALL)
    start, yaw = start_pose(scene, "lamp_side")
    result = run_episode(Scenario(scene_file=str(LAMP_HALL), start=list(start),
                                  start_yaw_deg=yaw, seed=1, duration_s=60.0))
    assert result.outcome != "landed", result.summary_line()
    lamp_xy = np.asarray(scene.emitters[1].position[:2])
    assert np.linalg.norm(np.asarray(result.final_position_m[:2]) - lamp_xy) < 0.3
