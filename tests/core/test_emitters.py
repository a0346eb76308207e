"""Radiation patterns, emitters and the IR bulb calibration against closed forms."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, signal

from aira_drake.light import emitters
from aira_drake.sensing import photodiode
from aira_drake.scene import schema as scene
from aira_drake.scene.loading import load_scene
from aira_drake.light import spectra

REPO = Path(__file__).resolve().parents[2]

TABLE = scene.Tabulated(angles_deg=[0.0, 20.0, 45.0, 70.0, 100.0, 130.0],
                        relative_intensity=[1.0, 0.9, 0.6, 0.5, 0.2, 0.0])

PATTERN_CONFIGS = {
    "lambertian_m0": scene.Lambertian(order=0.0),
    "lambertian_m1": scene.Lambertian(order=1.0),
    "lambertian_m4.8188": scene.Lambertian(order=4.8188),
    "lambertian_m20": scene.Lambertian(order=20.0),
    "half_angle_60": scene.Lambertian(half_power_angle_deg=60.0),
    "half_angle_30": scene.Lambertian(half_power_angle_deg=30.0),
    "half_angle_15": scene.Lambertian(half_power_angle_deg=15.0),
    "tabulated": TABLE,
    **{name: scene.PaperSource(name=name) for name in scene.PAPER_SOURCE_NAMES},
}


def _power_per_watt(pattern) -> float:
    """2 pi * integral I sin(theta) dtheta by adaptive quadrature, split at the kinks."""
    breaks = np.radians([0.0, 20.0, 45.0, 70.0, 90.0, 100.0, 120.0, 130.0, 180.0])

    def integrand(t):
        return 2.0 * math.pi * float(pattern.intensity_per_watt(np.array(t))) * math.sin(t)

    return sum(integrate.quad(integrand, a, b, limit=200, epsabs=1e-12)[0]
               for a, b in zip(breaks[:-1], breaks[1:]))


@pytest.mark.parametrize("key", list(PATTERN_CONFIGS))
def test_pattern_integrates_to_one_per_watt(key):
    pattern = emitters.make_pattern(PATTERN_CONFIGS[key])
    assert _power_per_watt(pattern) == pytest.approx(1.0, rel=5e-3)


@pytest.mark.parametrize("phi_deg, order", [(60.0, 1.0), (45.0, 2.0), (30.0, 4.8188),
                                            (20.0, 11.143), (15.0, 19.994)])
def test_order_from_half_power_angle(phi_deg, order):
    m = emitters.lambertian_order_from_half_power_angle(math.radians(phi_deg))
    assert m == pytest.approx(order, rel=1e-4)
    pattern = emitters.make_pattern(scene.Lambertian(half_power_angle_deg=phi_deg))
    i0, ihalf = pattern.intensity_per_watt(np.radians([0.0, phi_deg]))
    assert ihalf / i0 == pytest.approx(0.5, rel=1e-9)


@pytest.mark.parametrize("m", [0.0, 1.0, 4.8188, 20.0])
def test_cos_m_law(m):
    pattern = emitters.LambertianPattern(m)
    theta = np.radians(np.linspace(0.0, 89.0, 37))
    intensity = pattern.intensity_per_watt(theta)
    assert intensity[0] == (m + 1.0) / (2.0 * math.pi)
    np.testing.assert_allclose(intensity / intensity[0], np.cos(theta) ** m, rtol=1e-12)
    behind = pattern.intensity_per_watt(np.radians([90.5, 120.0, 180.0]))
    np.testing.assert_array_equal(behind, 0.0)


def test_tabulated_interpolates_linearly_and_stops_at_last_angle():
    pattern = emitters.make_pattern(TABLE)
    i = pattern.intensity_per_watt(np.radians([0.0, 10.0, 57.5, 115.0, 131.0, 180.0]))
    rel = i / i[0]
    np.testing.assert_allclose(rel[:4], [1.0, 0.95, 0.55, 0.1], rtol=1e-12)
    np.testing.assert_array_equal(rel[4:], 0.0)


def test_point_emitter_follows_its_axis():
    rng = np.random.default_rng(7)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    pattern = emitters.LambertianPattern(4.0)
    source = emitters.PointEmitter("s", np.array([1.0, 2.0, 3.0]), 2.5 * axis, 2.0,
                                   pattern)
    # Directions at known angles from the axis: rotate the axis about a perpendicular.
    perp = np.cross(axis, [1.0, 0.0, 0.0])
    perp /= np.linalg.norm(perp)
    angles = np.radians([0.0, 10.0, 30.0, 60.0, 89.0, 100.0, 180.0])
    dirs = np.cos(angles)[:, None] * axis + np.sin(angles)[:, None] * perp
    expected = 2.0 * 5.0 / (2.0 * math.pi) * np.where(angles < math.pi / 2,
                                                      np.cos(angles) ** 4, 0.0)
    np.testing.assert_allclose(source.intensity_w_sr(dirs), expected, rtol=1e-12,
                               atol=1e-15)
    # The world +z direction is not special: along +z the source is at axis.z.
    along_z = source.intensity_w_sr(np.array([[0.0, 0.0, 1.0]]))[0]
    assert along_z == pytest.approx(2.0 * 5.0 / (2.0 * math.pi) * max(axis[2], 0.0) ** 4)


def _plane_irradiance(pattern, r, height=1.0):
    """E on a plane `height` above the source, receiver facing down: I cos(theta) / d^2."""
    theta = np.arctan2(np.abs(r), height)
    d2 = r**2 + height**2
    return pattern.intensity_per_watt(theta) * np.cos(theta) / d2


def test_bulb_field_single_central_peak_falling_outwards():
    bulb = emitters.paper_pattern("ir_bulb")
    r = np.linspace(0.0, 3.0, 601)
    e = _plane_irradiance(bulb, r)
    assert np.argmax(e) == 0
    assert np.all(np.diff(e) < 0.0)


def test_bulb_emits_near_the_horizontal_and_not_backwards():
    bulb = emitters.paper_pattern("ir_bulb")
    i0 = bulb.intensity_per_watt(0.0)
    side = bulb.intensity_per_watt(np.radians([85.0, 88.0, 90.0]))
    assert np.all(side > 0.4 * i0)
    back = bulb.intensity_per_watt(np.radians([125.0, 150.0, 180.0]))
    np.testing.assert_array_equal(back, 0.0)


def _peaks(x, y):
    idx, _ = signal.find_peaks(y)
    return x[idx]


def test_vcsel_no_lens_is_bimodal_and_symmetric():
    x = np.linspace(-1.0, 1.0, 2001)
    e = _plane_irradiance(emitters.paper_pattern("vcsel_no_lens"), x)
    peaks = _peaks(x, e)
    assert len(peaks) == 2
    assert peaks[0] == pytest.approx(-peaks[1], abs=1e-9)
    assert peaks[1] > 0.05
    assert e[1000] < 0.5 * e.max()  # x = 0: a clear dip between the two peaks


@pytest.mark.parametrize("name", ["vcsel_lens1", "vcsel_lens2"])
def test_vcsel_lens_peaks_further_out_with_central_minimum(name):
    x = np.linspace(-2.0, 2.0, 4001)
    no_lens = _peaks(x, _plane_irradiance(emitters.paper_pattern("vcsel_no_lens"), x))
    e = _plane_irradiance(emitters.paper_pattern(name), x)
    peaks = _peaks(x, e)
    assert len(peaks) == 2
    assert peaks[1] > 1.5 * no_lens[1]
    centre = 2000
    assert e[centre] > 0.0  # the diffuser fills the centre in ...
    assert e[centre] < e[centre + 50] and e[centre] < e[centre - 50]  # ... a local minimum


def test_vcsel_footprint_peak_matches_closed_form():
    pattern = emitters.paper_pattern("vcsel_lens2")
    u = np.linspace(0.0, 2.0, 200001)
    e = _plane_irradiance(pattern, u)
    assert u[np.argmax(e)] == pytest.approx(pattern.footprint_peak_tan(), abs=2e-5)


def test_emitters_from_default_scene():
    hall = load_scene(REPO / "scenes" / "los_hall.yaml")
    (bulb,) = emitters.emitters_from_scene(hall)
    assert bulb.name == "ir_bulb"
    np.testing.assert_array_equal(bulb.p_WS, [0.0, 0.0, 0.05])
    np.testing.assert_array_equal(bulb.axis_W, [0.0, 0.0, 1.0])
    assert isinstance(bulb.pattern, emitters.IrBulbPattern)
    # Straight up: P * K, with K the bulb's closed-form on-axis value.
    mu_b = math.cos(math.radians(emitters.IR_BULB_BASE_CUTOFF_DEG))
    k = 1.0 / (2.0 * math.pi * (0.75 - 0.5 * (mu_b / 2 + mu_b**2 / 6)))
    up = bulb.intensity_w_sr(np.array([[0.0, 0.0, 1.0]]))[0]
    assert up == pytest.approx(bulb.radiant_power_w * k, rel=1e-12)


def test_scene_files_carry_the_calibrated_power():
    hall = load_scene(REPO / "scenes" / "los_hall.yaml")
    p = emitters.IR_BULB_RADIANT_POWER_W
    assert hall.emitters[0].radiant_power_w == pytest.approx(p, rel=0.01)
    assert scene.Emitter().radiant_power_w == pytest.approx(p, rel=0.01)


def _side_facing_signal_lsb(ground_distance_m):
    """Direct signal (above dark) in LSB of a side-facing OPT101 + ADC, computed here."""
    pd = photodiode.Opt101Params()
    bulb = emitters.PointEmitter("bulb", np.array([0.0, 0.0, 0.05]),
                                 np.array([0.0, 0.0, 1.0]),
                                 emitters.IR_BULB_RADIANT_POWER_W,
                                 emitters.paper_pattern("ir_bulb"))
    p_WP = np.array([ground_distance_m, 0.0, 1.2])
    n_W = np.array([-1.0, 0.0, 0.0])  # horizontal, facing the bulb
    to_pd = p_WP - bulb.p_WS
    d = np.linalg.norm(to_pd)
    intensity = bulb.intensity_w_sr(to_pd[None, :])[0]
    cos_psi = float(np.dot(-to_pd / d, n_W))
    # Behind the default filter stack the bulb's light counts with its spectral weight.
    e = (intensity / d**2 * photodiode.angular_response(cos_psi, pd)
         * spectra.ir_bulb_default_stack_weight())
    signal_v = photodiode.mean_output_voltage(e, pd) - pd.dark_output_v
    return signal_v / (8.192 / 2**16)


def test_calibration_one_lsb_at_40_m():
    assert _side_facing_signal_lsb(40.0) == pytest.approx(1.0, rel=0.05)
    assert _side_facing_signal_lsb(20.0) > 3.0
    assert _side_facing_signal_lsb(60.0) < 1.0


def test_calibrated_power_is_physically_plausible():
    # An IR LED bulb of a few electrical watts at ~30 % wall-plug efficiency.
    assert 0.1 < emitters.IR_BULB_RADIANT_POWER_W < 3.0


def test_bad_configs_are_rejected():
    with pytest.raises(ValueError):
        emitters.make_pattern(scene.Lambertian())
    with pytest.raises(ValueError):
        emitters.make_pattern(scene.Lambertian(order=1.0, half_power_angle_deg=60.0))
    with pytest.raises(ValueError):
        emitters.make_pattern(scene.PaperSource(name="laser"))
    with pytest.raises(ValueError):
        emitters.lambertian_order_from_half_power_angle(math.radians(90.0))
