"""The altimeter, the reading filter and the board mismatch in the landing Diagram."""

import numpy as np
import pytest

from aira_drake.sensing import altimeter
from aira_drake.sensing import pd_mismatch
from aira_drake.sensing import photodiode
from aira_drake.sensing.reading_filter import ReadingFilterParams
from aira_drake.scenario import Scenario
from systems import diagram as names
from systems.run.episode_runner import simulate_episode


def _ten_hz_amplitude(t, v):
    """V, amplitude of the 10 Hz (altimeter period) component of a series."""
    phase = np.exp(-2j * np.pi * 10.0 * t)
    return 2.0 * abs(np.mean((v - v.mean()) * phase))


@pytest.fixture(scope="module")
def hover_logs():
    """3 s of the AIRA yaw sweep at 0.6 m, 3 m from the pad, on bare photodiodes
    (filters: [], explicitly): the downward PDs (1, 2) see 3.7 mV bursts over the 0.3
    floor. Behind the default filter stack the burst's 940 nm line is blocked to
    ~0.09 % (3 uV, under the ADC's 125 uV step), which leaves the rolling-minimum
    filter nothing to remove; this fixture flew with the default stack before the
    burst went through the filters."""
    scenario = Scenario(start=[3.0, 0.0, 0.6], duration_s=3.0, seed=2, filters=[],
                        altimeter=altimeter.AltimeterParams(enabled=True),
                        reading_filter=ReadingFilterParams(enabled=True))
    return simulate_episode(scenario)[1]


def test_raw_readings_carry_the_bursts_and_the_filtered_ones_do_not(hover_logs):
    t, raw = hover_logs[names.LOG_READINGS]
    t_f, filtered = hover_logs[names.LOG_FILTERED_READINGS]
    assert np.array_equal(t, t_f)
    late = t > 0.5
    for pd in (1, 2):
        burst = _ten_hz_amplitude(t[late], raw[pd, late])
        left = _ten_hz_amplitude(t[late], filtered[pd, late])
        assert burst > 0.5e-3, burst  # a 33 % duty square wave of ~3 mV
        assert left < 0.2 * burst, (left, burst)
        # The filter only removes light: filtered <= raw.
        assert np.all(filtered[pd, late] <= raw[pd, late] + 1e-12)


def test_behind_the_default_filters_the_bursts_stay_under_one_adc_step():
    # The hover above with the scenario's default filter stack, altimeter on and off:
    # the 940 nm burst reaches the PDs at ~0.09 % (3 uV at 0.6 m), so the raw readings
    # agree but for the odd sample tipped over an ADC step (measured: 1 of 228).
    logs = {}
    for enabled in (True, False):
        scenario = Scenario(start=[3.0, 0.0, 0.6], duration_s=3.0, seed=2,
                            altimeter=altimeter.AltimeterParams(enabled=enabled),
                            reading_filter=ReadingFilterParams(enabled=True))
        logs[enabled] = simulate_episode(scenario)[1][names.LOG_READINGS][1]
    step_v = photodiode.lsb_v(scenario.adc)
    difference = np.abs(logs[True] - logs[False])
    assert difference.max() <= step_v * (1 + 1e-9), difference.max()
    assert np.mean(difference == 0.0) > 0.95


def test_without_the_altimeter_raw_and_filtered_readings_agree():
    # 8 s: ~600 readings, enough for the fraction the filter touches (a few %, noise
    # above its threshold) to be measured, not drawn.
    scenario = Scenario(start=[3.0, 0.0, 0.6], duration_s=8.0, seed=2,
                        altimeter=altimeter.AltimeterParams(enabled=False),
                        reading_filter=ReadingFilterParams(enabled=True))
    logs = simulate_episode(scenario)[1]
    raw, filtered = logs[names.LOG_READINGS][1], logs[names.LOG_FILTERED_READINGS][1]
    assert np.mean(np.isclose(raw, filtered, rtol=0, atol=1e-12)) > 0.95


def test_the_board_mismatch_is_drawn_from_the_seed_and_calibrated_at_start_up():
    from systems.diagram import MakeLandingDiagram

    scenario = Scenario(duration_s=1.0, seed=5,
                        pd_mismatch=pd_mismatch.PdMismatchParams(enabled=True))
    diagrams = [MakeLandingDiagram(scenario) for _ in range(2)]
    boards, estimates = [], []
    for diagram in diagrams:
        context = diagram.CreateDefaultContext()
        pds = diagram.GetSubsystemByName(names.PHOTODIODES)
        filt = diagram.GetSubsystemByName(names.READING_FILTER)
        boards.append(pds.mismatch(pds.GetMyContextFromRoot(context)))
        estimates.append(filt.calibration(filt.GetMyContextFromRoot(context)))
    assert np.array_equal(boards[0].gains, boards[1].gains)
    assert not np.allclose(boards[0].gains, 1.0)
    assert np.abs(estimates[0].offsets_v - boards[0].offsets_v).max() < 2e-4
    other = MakeLandingDiagram(Scenario(duration_s=1.0, seed=6,
                                        pd_mismatch=pd_mismatch.PdMismatchParams(enabled=True)))
    context = other.CreateDefaultContext()
    pds = other.GetSubsystemByName(names.PHOTODIODES)
    board = pds.mismatch(pds.GetMyContextFromRoot(context))
    assert not np.allclose(board.gains, boards[0].gains)


def test_scenario_rejects_a_filter_window_shorter_than_the_burst_period():
    from aira_drake.scenario import validate_scenario
    from aira_drake.typed_yaml import SceneError

    scenario = Scenario(altimeter=altimeter.AltimeterParams(enabled=True, period_s=0.2),
                        reading_filter=ReadingFilterParams(enabled=True, burst_period_s=0.1))
    with pytest.raises(SceneError, match="reading_filter.burst_period_s"):
        validate_scenario(scenario)
    with pytest.raises(SceneError, match="altimeter"):
        validate_scenario(Scenario(altimeter=altimeter.AltimeterParams(on_time_s=0.2)))


def test_the_example_scenario_loads_with_the_altimeter_and_filter_on():
    from aira_drake.scenario import load_scenario

    scenario = load_scenario("scenes/scenarios/altimeter_interference.yaml")
    assert scenario.altimeter.enabled and scenario.reading_filter.enabled
    assert scenario.altimeter.on_time_s == 0.033 and scenario.servo.play_deg == 1.8
    assert scenario.filters == []  # bare photodiodes: the default stack blocks the bursts


@pytest.mark.parametrize("filtered, delay_samples", [(True, 0), (False, 0), (True, 1)])
def test_the_guidance_is_told_how_old_its_readings_light_is(filtered, delay_samples):
    """The bulb goes out at 1.01 s, between two ADC samples. What the Guidance will read
    at each instant t is what its readings port holds just before t (Drake's
    discrete updates at t all read the state from before t): the drop reaches it
    reading_latency_s after the first sample that saw the bulb out (1.02 s): one
    sample period, with the reading filter (direct feedthrough) or without; with
    delay_samples, that many more."""
    from pydrake.systems.analysis import Simulator

    from aira_drake import faults
    from systems.diagram import MakeLandingDiagram, reading_latency_s

    scenario = Scenario(start=[0.5, 0.0, 1.1], duration_s=2.0, reflection_bounces=0,
                        altimeter=altimeter.AltimeterParams(enabled=False),
                        reading_filter=ReadingFilterParams(enabled=filtered,
                                                           delay_samples=delay_samples),
                        faults=[faults.BulbOff(start_s=1.01, duration_s=10.0)])
    diagram = MakeLandingDiagram(scenario)
    guide = diagram.GetSubsystemByName(names.GUIDANCE)
    simulator = Simulator(diagram)
    simulator.Initialize()
    period = 1.0 / scenario.adc.sample_rate_hz
    first_dark = None
    for k in range(48, 60):  # the ADC's instants from 0.96 s to 1.18 s
        t = k * period
        simulator.AdvanceTo(t - 1e-6)
        guide_context = guide.GetMyContextFromRoot(simulator.get_context())
        down = guide.get_readings_input_port().Eval(guide_context)[1]
        if down < scenario.photodiode.dark_output_v + 1e-3 and first_dark is None:
            first_dark = t
    assert first_dark is not None
    latency = reading_latency_s(scenario)
    assert latency == pytest.approx((1 + delay_samples) * period)
    assert first_dark - 1.02 == pytest.approx(latency, abs=1e-6)
