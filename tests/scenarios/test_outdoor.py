"""Daylight on open ground (scenes/outdoor.yaml, aira_drake/light/daylight.py).

Paper ("Outdoors"): sunlight saturates the bare photodiode; with the filters the field
is the indoor one plus a DC offset, gradients unchanged, and AIRA still works.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from aira_drake.light import emitters as emitters_lib
from aira_drake.sensing import photodiode
from aira_drake.light import spectra
from aira_drake.light.daylight import Daylight, sun_direction_W
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scenario import Scenario
from aira_drake.scene.loading import load_scene
from aira_drake.scene.schema import Ambient
from aira_drake.light.direct import direct_irradiance
from systems.run.episode_runner import run_episode

REPO = Path(__file__).resolve().parents[2]
OUTDOOR = REPO / "scenes" / "outdoor.yaml"
DOWN, UP = [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]
# Full sun: clear-sky beam 900 W/m^2 at 60 deg elevation plus 100 W/m^2 of sky, i.e.
# ~880 W/m^2 global on the ground (AM1.5's 1000 W/m^2 is the tilted-panel value).
FULL_SUN = Ambient(sun_irradiance_w_m2=900.0, sun_elevation_deg=60.0,
                   sky_irradiance_w_m2=100.0, ground_albedo=0.2)


def _volts(effective_irradiance):
    return photodiode.mean_output_voltage(effective_irradiance, photodiode.Opt101Params())


def test_daylight_matches_the_isotropic_sky_closed_forms():
    day = Daylight(FULL_SUN, [])
    el = math.radians(60.0)
    side_to_sun = [math.cos(0.0), 0.0, 0.0]  # horizontal, facing the sun's azimuth
    down, up, side = day.irradiance_w_m2([DOWN, UP, side_to_sun])
    ground = 900.0 * math.sin(el) + 100.0
    assert up == pytest.approx(ground)  # beam on the horizontal plus the whole sky
    assert down == pytest.approx(0.2 * ground)  # the lit ground, seen whole
    assert side == pytest.approx(900.0 * math.cos(el) + 0.5 * 100.0 + 0.5 * 0.2 * ground)
    np.testing.assert_allclose(sun_direction_W(60.0, 90.0), [0.0, 0.5, math.sqrt(0.75)],
                               atol=1e-15)


def test_full_sun_saturates_the_opt101_with_and_without_the_filters():
    v_sat = photodiode.saturation_voltage(photodiode.Opt101Params())
    bare = _volts(Daylight(FULL_SUN, []).effective_irradiance([DOWN]))[0]
    filtered = _volts(Daylight(FULL_SUN, spectra.default_filter_stack())
                      .effective_irradiance([DOWN]))[0]
    assert bare > 50.0 * v_sat  # ~250 V of demand on a 3.7 V output
    # Through the sampled chain (noise, clipping, ADC) the reading sits at the swing.
    adc = photodiode.AdcParams()
    e_bare = Daylight(FULL_SUN, []).effective_irradiance([DOWN] * 50)
    readings = photodiode.sample_readings_v(e_bare, photodiode.Opt101Params(), adc,
                                            np.random.default_rng(3))
    ceiling = photodiode.counts_to_volts(photodiode.quantize(v_sat, adc), adc)
    np.testing.assert_array_equal(readings, ceiling)
    # Even through the 850 nm stack, the ground-reflected sun alone exceeds the swing:
    # the bulb-calibrated 1 MOhm gain is too high for full sun (see outdoor.yaml).
    assert filtered > 2.0 * v_sat


def test_outdoor_sky_saturates_bare_photodiodes_only():
    scene = load_scene(OUTDOOR)
    v_sat = photodiode.saturation_voltage(photodiode.Opt101Params())
    normals = [DOWN, [1.0, 0.0, 0.0]]  # the array's and the motorized PD's extremes
    bare = _volts(Daylight(scene.ambient, []).effective_irradiance(normals))
    filtered = _volts(Daylight(scene.ambient, spectra.default_filter_stack())
                      .effective_irradiance(normals))
    assert np.all(bare > v_sat)
    assert np.all(filtered < 0.8 * v_sat)  # headroom left for the bulb


def test_outdoor_field_is_the_indoor_one_plus_a_dc_offset():
    scene = load_scene(OUTDOOR)
    geometry = SceneGeometry.from_scene(scene)
    sources = emitters_lib.emitters_from_scene(scene)
    filters = spectra.default_filter_stack()
    x = np.linspace(-2.0, 2.0, 81)
    p = np.column_stack([x, np.zeros_like(x), np.full_like(x, 1.1)])
    n = np.tile(DOWN, (len(x), 1))
    w = spectra.emitter_weights(scene.emitters, filters)
    night = w[0] * direct_irradiance(geometry, sources, p, n)
    day = night + Daylight(scene.ambient, filters).effective_irradiance(n)
    offset = day - night
    assert offset.min() > 0.0 and np.ptp(offset) < 1e-12 * offset.max()  # pure DC
    np.testing.assert_allclose(np.gradient(day, x), np.gradient(night, x), atol=1e-12)
    # The offset is larger than the bulb's whole signal at 1.1 m and 2 m out.
    assert offset[0] > night[0]
    # Read out, the filtered field keeps its shape; the bare one is clipped flat.
    v_sat = photodiode.saturation_voltage(photodiode.Opt101Params())
    assert _volts(day).max() < v_sat
    bare_day = (spectra.emitter_weights(scene.emitters, [])[0]
                * direct_irradiance(geometry, sources, p, n)
                + Daylight(scene.ambient, []).effective_irradiance(n))
    assert np.all(_volts(bare_day) > v_sat)


def test_downward_array_lands_outdoors_with_filters_and_misses_without():
    # On the realistic defaults it touched down 32 cm off the pad until the centring's
    # integral ran whenever the drone held still over the light (session 12,
    # docs/guidance.md "Centring with a drifting estimate"); it was an xfail till then.
    kwargs = dict(scene_file=str(OUTDOOR), rig="arpd3", start=[0.5, 0.1, 1.1], seed=1,
                  duration_s=40.0)
    filtered = run_episode(Scenario(**kwargs))
    assert filtered.outcome == "landed", filtered.summary_line()
    assert filtered.landing_error_m < 0.10
    bare = run_episode(Scenario(filters=[], **kwargs))
    # Saturated, the three readings are equal from the start: the array sees "centred"
    # and descends where it is.
    assert bare.landing_error_m is None or bare.landing_error_m > 0.3, bare.summary_line()


def test_aira_lands_outdoors_with_filters():
    # An xfail on the realistic defaults until session 13 (timed out over 40 s): the
    # yaw sweep followed a false lobe that the drone's own attitude made in daylight
    # (yaw_search.attitude_corrected_v), and over the pad the array's consistency check
    # took the motorized PD, aimed at the ground, for dark (recovery.sensor_fault).
    # Daylight's tilt dependence (a side-facing PD sees half sky, a downward one the
    # darker ground: 1.4 V against the bulb's ~25 mV at 3 m) makes guidance sweep the
    # tilt facing away from the light too and take every level above the fitted
    # daylight model (aira_drake.guidance.yaw_search and tilt_sweep, ambient_contrast_ratio); it then switches to
    # the array near the pad, as indoors, and lands.
    result = run_episode(Scenario(scene_file=str(OUTDOOR), start=[3.0, 0.0, 1.1], seed=1,
                                  duration_s=40.0))
    assert result.outcome == "landed", result.summary_line()
    assert result.landing_error_m < 0.10
    assert [p for _, p in result.phases][:4] == ["yaw_sweep", "face_max", "tilt_sweep",
                                                 "advance"]


def test_aira_lands_under_daylight_that_does_not_depend_on_orientation(tmp_path):
    # The same sky over a white ground (albedo 1): every orientation sees the same
    # daylight, a pure DC offset, and AIRA lands. With the real ground (albedo 0.2) the
    # same sky needs the daylight model (the test above).
    text = OUTDOOR.read_text()
    text = text.replace("sky_irradiance_w_m2: 40.0", "sky_irradiance_w_m2: 10.0")
    text = text.replace("ground_albedo: 0.2", "ground_albedo: 1.0")
    white = tmp_path / "outdoor_white_ground.yaml"
    white.write_text(text)
    scene = load_scene(white)
    day = Daylight(scene.ambient, spectra.default_filter_stack())
    side_down_up = day.irradiance_w_m2([[1.0, 0.0, 0.0], DOWN, UP])
    np.testing.assert_allclose(side_down_up, 10.0, rtol=1e-12)
    result = run_episode(Scenario(scene_file=str(white), start=[3.0, 0.0, 1.1], seed=1,
                                  duration_s=40.0))
    assert result.outcome == "landed", result.summary_line()
    assert result.landing_error_m < 0.10
