"""The rolling-minimum burst filter on synthetic series, and its LeafSystem."""

import numpy as np
import pytest

from aira_drake.sensing import reading_filter as rf
from aira_drake.sensing.photodiode import AdcParams, Opt101Params
from aira_drake.sensing.reading_constants import reading_constants

READING = reading_constants(Opt101Params(), AdcParams())  # what the filter assumes
DARK_V = READING.dark_v  # V, OPT101 dark output (7.5 mV)
# V rms, one reading's noise before rounding: the OPT101's averaged over one conversion
# and the ADC's (37 uV at 250 SPS; it was taken as the OPT101's 300 uV before).
NOISE_V = READING.noise_rms_v
# V rms, a reading's error with the rounding (51 uV), for a level moving across codes.
ERROR_V = READING.reading_noise_v
RATE_HZ = 50.0


def _adc(volts):
    """Readings as the ADC gives them: rounded to its step. The noise is below one LSB,
    so the rounding is what the filter's threshold must allow for."""
    return np.round(np.asarray(volts) / READING.lsb_v) * READING.lsb_v


def _bursts(k, period_samples=5, first=2, length=2):
    """Samples hit by a 100 ms-period burst 2 samples long (the 33 ms on-time)."""
    return ((k - first) % period_samples) < length


def test_window_spans_one_burst_period_plus_one_sample():
    assert rf.window_samples(rf.ReadingFilterParams(), RATE_HZ) == 6
    assert rf.window_samples(rf.ReadingFilterParams(burst_period_s=0.033), RATE_HZ) == 3
    with pytest.raises(ValueError, match="delay_samples"):
        rf.validate_reading_filter(rf.ReadingFilterParams(delay_samples=6), RATE_HZ)


def test_bursts_on_a_noisy_ramp_are_removed_and_clean_samples_kept():
    rng = np.random.default_rng(1)
    k = np.arange(500)
    light = DARK_V + 0.02 + 2e-5 * k  # rising 1 mV/s ... a slow approach
    burst = np.where(_bursts(k), 8e-3, 0.0)  # 8 mV: 64 LSB, 30 % of the light
    noisy = _adc(light + NOISE_V * rng.standard_normal(k.size))
    out = rf.filter_series(noisy + burst, rf.ReadingFilterParams(), RATE_HZ, READING)[:, 0]
    raw_rms = np.sqrt(np.mean((noisy + burst - light) ** 2))
    out_rms = np.sqrt(np.mean((out - light) ** 2))
    assert raw_rms > 4e-3
    assert out_rms < 1.5 * ERROR_V  # burst samples carried across by the trend
    clean = ~_bursts(k)
    # Nearly every clean sample passes unchanged (false alarms ~ a few percent).
    assert np.mean(out[clean] == noisy[clean]) > 0.95


def test_without_bursts_the_filter_changes_almost_nothing():
    rng = np.random.default_rng(2)
    k = np.arange(1000)
    noisy = _adc(DARK_V + 0.05 + 0.01 * np.sin(2 * np.pi * k / 200)
                 + NOISE_V * rng.standard_normal(k.size))
    out = rf.filter_series(noisy, rf.ReadingFilterParams(), RATE_HZ, READING)[:, 0]
    assert np.mean(out == noisy) > 0.97
    assert np.max(np.abs(out - noisy)) < 4 * ERROR_V


def test_a_dark_reading_flipping_between_two_codes_is_left_alone():
    # No light, the dark level half an LSB above a code: the 37 uV noise flips the
    # reading between two codes, a one-LSB step that 3 sigma of the noise (110 uV) does
    # not cover; the threshold's LSB term does (without it ~half the upper codes would
    # be taken for bursts and replaced).
    rng = np.random.default_rng(4)
    level = (np.floor(DARK_V / READING.lsb_v) + 0.5) * READING.lsb_v
    dark = _adc(level + NOISE_V * rng.standard_normal(1000))
    assert np.unique(dark).size >= 2
    out = rf.filter_series(dark, rf.ReadingFilterParams(), RATE_HZ, READING)[:, 0]
    assert np.array_equal(out, dark)


def test_a_genuine_step_or_fast_rise_is_followed_within_the_window():
    params = rf.ReadingFilterParams()
    w = rf.window_samples(params, RATE_HZ)
    step = np.r_[np.full(20, 0.02), np.full(30, 0.06)]
    out = rf.filter_series(step, params, RATE_HZ, READING)[:, 0]
    assert np.all(out[20 + w:] == 0.06)
    assert np.all(out[20:20 + w] <= 0.06)
    # A rise far faster than the threshold per sample is followed, W samples late at most.
    rise = np.r_[np.full(20, 0.01), 0.01 + 2e-3 * np.arange(1, 41)]
    out = rf.filter_series(rise, params, RATE_HZ, READING)[:, 0]
    assert np.all(out[20 + w:] == rise[20 + w:])


def test_delayed_interpolation_is_exact_on_a_noise_free_ramp():
    params = rf.ReadingFilterParams(delay_samples=3)
    k = np.arange(200)
    light = 0.02 + 1e-4 * k
    raw = light + np.where(_bursts(k), 5e-3, 0.0)
    out = rf.filter_series(raw, params, RATE_HZ, READING)[:, 0]
    assert out[20:] == pytest.approx(light[20 - 3:-3], abs=1e-12)
    # The causal filter extrapolates the trend: exact too on a ramp.
    causal = rf.filter_series(raw, rf.ReadingFilterParams(), RATE_HZ, READING)[:, 0]
    assert causal[20:] == pytest.approx(light[20:], abs=1e-12)


def test_small_bursts_below_the_threshold_pass_bounded():
    k = np.arange(300)
    light = np.full(k.size, 0.03)
    raw = light + np.where(_bursts(k), 0.5e-3, 0.0)  # below LSB + 3 sigma + 10 %
    out = rf.filter_series(raw, rf.ReadingFilterParams(), RATE_HZ, READING)[:, 0]
    assert np.max(np.abs(out - light)) <= 0.5e-3 + 1e-12


def test_reading_filter_system_matches_the_core_step_by_step():
    from pydrake.systems.analysis import Simulator

    from aira_drake.sensing import pd_mismatch
    from systems.sensors.reading_filter import ReadingFilter

    rng = np.random.default_rng(3)
    k = np.arange(40)
    raw = (0.02 + NOISE_V * rng.standard_normal((k.size, 2))
           + np.where(_bursts(k), 4e-3, 0.0)[:, None])
    calibration = pd_mismatch.PdMismatch(np.array([1.02, 0.97]), np.array([1e-3, -5e-4]))
    params = rf.ReadingFilterParams(enabled=True)
    system = ReadingFilter(2, params, RATE_HZ, READING, calibration)
    context = system.CreateDefaultContext()
    simulator = Simulator(system, context)
    dt = 1.0 / RATE_HZ
    outputs = []
    for i, row in enumerate(raw):
        system.get_raw_readings_input_port().FixValue(context, row)
        outputs.append(system.get_readings_output_port().Eval(context).copy())
        simulator.AdvanceTo((i + 0.5) * dt)  # the update at i dt files this sample
    corrected = pd_mismatch.corrected_readings_v(raw, calibration, DARK_V)
    expected = rf.filter_series(corrected, params, RATE_HZ, READING)
    assert np.array(outputs) == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize("num_photodiodes", [1, 3, 6])
@pytest.mark.parametrize("burst_period_s", [0.1, 0.2])
def test_the_few_photodiode_path_gives_the_array_paths_bits(num_photodiodes,
                                                            burst_period_s):
    """filter_step's Python-float path for a rig's few photodiodes and its array path
    agree bit for bit (outputs and memory) over bursts, rises, noise, exact zeros and
    every delay, so choosing either leaves an episode unchanged."""
    params = rf.ReadingFilterParams(burst_period_s=burst_period_s)
    w = rf.window_samples(params, RATE_HZ)
    rng = np.random.default_rng(num_photodiodes)
    n = num_photodiodes
    light = 0.3 + np.cumsum(0.004 * rng.standard_normal((300, n)), axis=0)
    light[100:140] = 0.0  # exact zeros: the sign of zero must survive the sums
    bursts = rng.choice([0.0, 0.2], (300, n), p=[0.8, 0.2])
    samples = np.round((light + bursts) / READING.lsb_v) * READING.lsb_v
    for delay in range(w):
        p = rf.ReadingFilterParams(burst_period_s=burst_period_s, delay_samples=delay)
        few = arrays = rf.initial_memory(n, w)
        for x in samples:
            few, out_few = rf._filter_step_few(few, x, p, READING)
            arrays, out_arrays = rf._filter_step_arrays(arrays, x, p, READING)
            if n == 1 and w > 8:
                # numpy sums a lone column pairwise from 8 rows on: filter_step keeps
                # the array path there, and the two may differ in the last bit.
                np.testing.assert_allclose(out_few, out_arrays, rtol=1e-12, atol=1e-15)
                continue
            assert out_few.tobytes() == out_arrays.tobytes()
            for field in ("recent_v", "recent_clean", "last_clean_v", "before_window_v"):
                a, b = getattr(few, field), getattr(arrays, field)
                assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), field
