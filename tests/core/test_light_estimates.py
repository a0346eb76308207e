"""Light estimates from photodiode readings against closed forms (no Drake)."""

import math

import numpy as np
import pytest

from aira_drake.guidance import rigs
from aira_drake.frames import wrap_angle
from aira_drake.guidance.light_estimates import (arpd_direction_H, arpd_gradient_H,
                                        best_tilt_from_ratio, fit_tilt_sweep,
                                        fit_yaw_lobe, fit_yaw_sweep,
                                        sweep_background_v,
                                        sweep_direction_error_rad,
                                        tilt_rate_rad_s, window_slope)

DARK_V = 7.5e-3  # V, OPT101 dark output (datasheet)
NOISE_V = 0.3e-3  # V rms, OPT101 dark noise (datasheet)


def test_fit_yaw_sweep_recovers_the_half_cosine_lobe_in_closed_form():
    # A side-facing cosine PD turning in place reads A max(cos(az - az0), 0) + dark:
    # first harmonic A/2 at az0, mean A/pi (Fourier series of a half-wave rectified cosine).
    az = np.linspace(0.0, 2 * math.pi, 720, endpoint=False) - 1.0
    A, az0 = 0.05, 2.2
    v = DARK_V + A * np.maximum(np.cos(az - az0), 0.0)
    fit = fit_yaw_sweep(az, v, 36)
    assert wrap_angle(fit.angle_rad - az0) == pytest.approx(0.0, abs=1e-6)
    assert fit.amplitude_v == pytest.approx(A / 2, rel=1e-3)
    assert fit.offset_v == pytest.approx(DARK_V + A / math.pi, rel=1e-3)


def test_sweep_background_is_the_level_facing_away_from_the_light():
    az = np.linspace(0.0, 2 * math.pi, 360, endpoint=False)
    background = DARK_V + 0.02
    v = background + 0.05 * np.maximum(np.cos(az - 0.4), 0.0)
    assert sweep_background_v(az, v, 36) == pytest.approx(background, abs=1e-12)
    rng = np.random.default_rng(2)
    noisy = v + rng.normal(0.0, NOISE_V, v.size)
    assert sweep_background_v(az, noisy, 36) == pytest.approx(background, abs=2e-4)


def test_fit_yaw_sweep_is_not_biased_by_uneven_sampling():
    # Ten times denser sampling on one side of the peak moves an unweighted fit.
    rng = np.random.default_rng(3)
    az = np.r_[np.linspace(0.0, 2 * math.pi, 100, endpoint=False),
               rng.uniform(0.3, 1.0, 400)]
    az0 = 0.9
    v = DARK_V + 0.02 * np.maximum(np.cos(az - az0), 0.0) + rng.normal(0, NOISE_V, az.size)
    fit = fit_yaw_sweep(az, v, 36)
    assert abs(wrap_angle(fit.angle_rad - az0)) < math.radians(3.0)


def test_fit_tilt_sweep_finds_the_best_tilt_of_a_cosine_pd():
    tilt = np.linspace(0.0, math.pi / 2, 50)
    for best in (0.1, 0.6, 1.3):
        v = DARK_V + 0.1 * np.cos(tilt - best)
        found, peak = fit_tilt_sweep(tilt, v)
        assert found == pytest.approx(best, abs=1e-6)
        # Mean of cos over +/-10 deg around the maximum: sin(10 deg)/(10 deg) = 0.99493.
        assert peak - DARK_V == pytest.approx(0.1 * 0.99493, rel=5e-3)
    rng = np.random.default_rng(0)
    noisy = DARK_V + 0.01 * np.cos(tilt - 0.7) + rng.normal(0, NOISE_V, tilt.size)
    assert fit_tilt_sweep(tilt, noisy)[0] == pytest.approx(0.7, abs=math.radians(3))


def test_window_slope_of_a_line():
    t = np.linspace(2.0, 3.0, 26)
    slope, mean = window_slope(t, 0.4 + 0.25 * t)
    assert slope == pytest.approx(0.25)
    assert mean == pytest.approx(0.4 + 0.25 * 2.5)


def test_tilt_rate_keeps_a_pd_aimed_at_a_point_source():
    # Straight approach at height h: best tilt atan(h/r), E ~ 1/d^2.
    h, speed = 1.05, 0.5
    for r in (0.5, 2.0, 8.0):
        eps = 1e-6
        dtilt = (math.atan2(h, r - speed * eps) - math.atan2(h, r)) / eps
        dlnE = (-math.log(h**2 + (r - speed * eps) ** 2) + math.log(h**2 + r**2)) / eps
        assert tilt_rate_rad_s(math.atan2(h, r), dlnE) == pytest.approx(dtilt, rel=1e-4)
    # Integrated from the right start, the tilt follows the geometry from 10 m to 0.5 m.
    r, tilt, dt = 10.0, math.atan2(h, 10.0), 0.01
    while r > 0.5:
        dlnE = 2 * r * speed / (h**2 + r**2)  # d(ln E)/dt for E = 1/(h^2 + r^2)
        tilt += tilt_rate_rad_s(tilt, dlnE) * dt
        r -= speed * dt
    assert tilt == pytest.approx(math.atan2(h, r), abs=math.radians(0.5))


def test_best_tilt_from_ratio_inverts_the_cosine_model():
    for elevation in (0.15, 0.6, 1.2):
        for tilt in (0.0, 0.4, 1.0):
            ratio = math.sin(elevation) / math.cos(tilt - elevation)
            assert best_tilt_from_ratio(ratio, tilt) == pytest.approx(elevation)
    assert best_tilt_from_ratio(2.0, 1.0) == pytest.approx(math.pi / 2)


def test_arpd_gradient_of_a_linear_field_is_exact():
    g = np.array([0.3, -0.7])  # V/m
    for name in ("arpd3", "arpd6", "aira"):
        rig = rigs.make_rig(name)
        p = np.array([m.p_BP[:2] for m in rig.mounts])
        v = 0.2 + p @ g
        np.testing.assert_allclose(arpd_gradient_H(rig, v), g, atol=1e-12)
        n, R = len(rig.mounts), 0.04
        np.testing.assert_allclose(arpd_direction_H(rig, v, DARK_V)[:2],
                                   n * R**2 / 2 * g, atol=1e-12)
    # Two PDs on the x axis see only the x component.
    rig2 = rigs.make_rig("arpd2")
    v2 = 0.2 + np.array([m.p_BP[:2] for m in rig2.mounts]) @ g
    np.testing.assert_allclose(arpd_gradient_H(rig2, v2), [g[0], 0.0], atol=1e-12)


def test_sweep_direction_error_matches_the_spread_of_noisy_fits():
    # 100 samples of c + a cos(az - 0.3) with noise at a third of a: the fitted angle's
    # spread over many noisy sweeps is what the closed form predicts.
    rng = np.random.default_rng(5)
    az = np.linspace(0.0, 2.0 * math.pi, 100, endpoint=False)
    amplitude, noise = 1e-3, 0.33e-3
    angles = []
    for _ in range(2000):
        v = 0.01 + amplitude * np.cos(az - 0.3) + rng.normal(0.0, noise, az.size)
        angles.append(fit_yaw_sweep(az, v, 36).angle_rad)
    spread = np.std(np.asarray(angles) - 0.3)
    fit = fit_yaw_sweep(az, 0.01 + amplitude * np.cos(az - 0.3), 36)
    predicted = sweep_direction_error_rad(fit, az.size, noise)
    assert predicted == pytest.approx(noise * math.sqrt(2.0 / az.size) / amplitude)
    assert spread == pytest.approx(predicted, rel=0.1)


def test_sweep_direction_error_is_capped_without_contrast():
    flat = fit_yaw_sweep(np.linspace(0, 6, 50), np.full(50, 0.01), 36)
    assert sweep_direction_error_rad(flat, 50, 1e-4) == pytest.approx(math.pi)


def _two_lobes(az, direct_az, behind_az, behind_fraction):
    """A side-facing cosine PD turning in place: the bulb's half-cosine lobe plus a lit
    wall's, behind_fraction as bright, from behind_az."""
    return (DARK_V + 0.02 * np.maximum(np.cos(az - direct_az), 0.0)
            + behind_fraction * 0.02 * np.maximum(np.cos(az - behind_az), 0.0))


def test_fit_yaw_lobe_ignores_light_from_behind_that_pulls_the_whole_turn():
    # A wall 160 deg from the bulb (the bright room behind a drone that has just come
    # through an opening) at 0.3 of the bulb: the first harmonic adds the two lobes'
    # vectors and turns 8 deg towards the wall; the readings within 60 deg of the
    # bulb's lobe hold none of the wall's light (it lights a PD facing within 90 deg
    # of it), so the lobe fit is exact.
    az = np.linspace(0.0, 2 * math.pi, 100, endpoint=False) + 0.05
    direct, behind = math.radians(-160.0), 0.0
    v = _two_lobes(az, direct, behind, 0.3)
    whole = wrap_angle(fit_yaw_sweep(az, v, 36).angle_rad - direct)
    lobe = fit_yaw_lobe(az, v, NOISE_V, 36)
    # Closed form of the first harmonic: the vector sum of the two lobes' A/2.
    expected = wrap_angle(math.atan2(math.sin(direct) + 0.3 * math.sin(behind),
                                     math.cos(direct) + 0.3 * math.cos(behind)) - direct)
    assert whole == pytest.approx(expected, abs=1e-3)
    assert abs(whole) > math.radians(7.0)
    assert wrap_angle(lobe.angle_rad - direct) == pytest.approx(0.0, abs=1e-6)


def test_fit_yaw_lobe_error_matches_the_spread_of_noisy_fits():
    rng = np.random.default_rng(6)
    az = np.linspace(0.0, 2.0 * math.pi, 100, endpoint=False)
    angles, errors = [], []
    for _ in range(1000):
        v = _two_lobes(az, 2.0, 2.0 + math.pi, 0.2) + rng.normal(0.0, NOISE_V, az.size)
        fit = fit_yaw_lobe(az, v, NOISE_V, 36)
        angles.append(wrap_angle(fit.angle_rad - 2.0))
        errors.append(fit.error_rad)
    assert abs(np.mean(angles)) < 0.2 * np.std(angles)  # unbiased
    assert np.std(angles) == pytest.approx(np.median(errors), rel=0.1)
    # The price of ignoring two thirds of the turn, in closed form: the sine
    # coefficient over +-60 deg has variance sigma^2 / (n/3 <sin^2>), <sin^2> = 1/2 -
    # sin(120 deg) / (4 pi/3), against the lobe's full height A = 0.02; the whole
    # turn's error is sigma sqrt(2 / n) / (A / 2): 1.13 times that.
    mean_sin2 = 0.5 - math.sin(math.radians(120.0)) / (4.0 * math.pi / 3.0)
    lobe = NOISE_V / math.sqrt(az.size / 3.0 * mean_sin2) / 0.02
    whole = NOISE_V * math.sqrt(2.0 / az.size) / 0.01
    assert np.median(errors) == pytest.approx(lobe, rel=0.1)
    assert lobe / whole == pytest.approx(1.13, abs=0.01)


def test_fit_yaw_lobe_reports_no_fit_without_a_peak():
    az = np.linspace(0.0, 2 * math.pi, 100, endpoint=False)
    assert fit_yaw_lobe(az, np.full(100, DARK_V), NOISE_V).error_rad == pytest.approx(math.pi)
    assert fit_yaw_lobe(az[:2], np.full(2, DARK_V), NOISE_V).error_rad == pytest.approx(math.pi)


def test_a_daylight_sweep_is_corrected_for_the_drones_own_attitude():
    """Outdoors a side-facing PD reads a + b (n . up), b of volts: an attitude transient
    at the start of the turn (3.5 deg, as mismatched motors give when the yaw rate
    starts) outweighs the bulb's lobe and turns the fitted heading. The slope b is the
    side PD's level less the downward PDs' (the ground, n . up = -1); taking b (n . up)
    out gives the heading back."""
    from aira_drake.guidance.yaw_search import attitude_corrected_v

    rng = np.random.default_rng(3)
    az = np.linspace(0.0, 2.0 * math.pi, 200, endpoint=False)
    direct = 2.6  # rad, the bulb's azimuth
    lobe = 0.022 * np.maximum(np.cos(az - direct), 0.0)  # V, 22 mV peak (3 m outdoors)
    t = az / (0.5 * math.pi)  # s at 90 deg/s
    up = 0.06 * np.exp(-((t - 0.6) / 0.25) ** 2) - 0.01 * np.exp(-((t - 1.0) / 0.3) ** 2)
    sky_and_ground_v, ground_v = 1.99, 0.68  # V, as in scenes/outdoor.yaml at 1.1 m
    b = sky_and_ground_v - ground_v
    v = sky_and_ground_v + lobe + b * up + rng.normal(0.0, 2e-4, az.size)
    raw = wrap_angle(fit_yaw_sweep(az, v, 36).angle_rad - direct)
    measured_b = sweep_background_v(az, v, 36) - ground_v
    assert measured_b == pytest.approx(b, abs=0.01)
    corrected = wrap_angle(fit_yaw_sweep(
        az, attitude_corrected_v(v, up, measured_b), 36).angle_rad - direct)
    assert abs(raw) > math.radians(20.0)  # the transient alone turns the heading
    assert abs(corrected) < math.radians(1.0)
    # A level drone: nothing to take out.
    flat = sky_and_ground_v + lobe
    assert np.array_equal(attitude_corrected_v(flat, np.zeros(az.size), b), flat)
