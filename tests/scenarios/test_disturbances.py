"""Velocity drift, wind, gust and turbulence drag, motor mismatch: models, systems,
controller trim, episodes."""

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from aira_drake.vehicle import disturbances as dist
from aira_drake.vehicle.airframe import vehicle_params
from aira_drake.vehicle.control import FlightControllerGains
from systems.plant.flight_controller import MakeFlightDiagram
from systems.plant.state_estimator import VelocityDriftEstimator
from systems.plant.wind import WindDrag


def test_one_minus_cosine_gust_closed_form():
    gust = dist.Gust(start_s=2.0, duration_s=4.0, peak_velocity_m_s=[2.0, -1.0, 0.0])
    for t in (0.0, 2.0, 6.0, 7.0):
        np.testing.assert_array_equal(dist.gust_velocity_m_s(gust, t), np.zeros(3))
    np.testing.assert_allclose(dist.gust_velocity_m_s(gust, 4.0), [2.0, -1.0, 0.0])
    # A quarter of the way in: (1 - cos(pi / 2)) / 2 = 1/2 of the peak.
    np.testing.assert_allclose(dist.gust_velocity_m_s(gust, 3.0), [1.0, -0.5, 0.0])
    steady = [0.3, 0.0, 0.0]
    np.testing.assert_allclose(dist.wind_velocity_m_s(steady, [gust, gust], 4.0),
                               [4.3, -2.0, 0.0])


def test_drag_is_quadratic_in_the_relative_air_velocity():
    area = dist.frontal_area_m2([0.11, 0.11, 0.04])
    assert area == pytest.approx(0.0044)
    f = dist.drag_force_N([2.0, 0.0, 0.0], [0.0, 0.0, 0.0], area)
    assert f[0] == pytest.approx(0.5 * 1.204 * 1.0 * 0.0044 * 4.0)
    assert f[1] == f[2] == 0.0
    # Flying with the wind at its speed: no drag; flying into still air: drag opposes.
    np.testing.assert_allclose(dist.drag_force_N([1.0, 0, 0], [1.0, 0, 0], area), 0.0)
    f = dist.drag_force_N([0.0, 0, 0], [0.0, 0.5, 0], area)
    assert f[1] == pytest.approx(-0.5 * 1.204 * 0.0044 * 0.25)


def test_drift_walk_spreads_as_rate_times_sqrt_time():
    rng = np.random.default_rng(0)
    rate, dt, steps, walks = 0.004, 0.1, 300, 4000  # 30 s
    b = np.zeros((walks, 2))
    for _ in range(steps):
        b = dist.drift_step(b, rate, dt, rng.standard_normal(b.shape))
    expected = rate * math.sqrt(steps * dt)  # 0.022 m/s at 30 s
    assert np.std(b) == pytest.approx(expected, rel=0.05)
    assert abs(np.mean(b)) < 3 * expected / math.sqrt(b.size)


def test_estimator_adds_its_bias_to_the_horizontal_velocity_only():
    est = VelocityDriftEstimator(0.01, 0.1)
    ctx = est.CreateDefaultContext()
    x = np.arange(13, dtype=float)
    est.get_drone_state_input_port().FixValue(ctx, x)
    est.get_noise_input_port().FixValue(ctx, [1.0, -2.0])
    np.testing.assert_array_equal(est.get_estimated_state_output_port().Eval(ctx), x)
    update = est.EvalUniquePeriodicDiscreteUpdate(ctx)
    bias = update.get_vector(0).value()
    np.testing.assert_allclose(bias, 0.01 * math.sqrt(0.1) * np.array([1.0, -2.0]))
    ctx.SetDiscreteState(0, bias)
    out = est.get_estimated_state_output_port().Eval(ctx)
    np.testing.assert_allclose(out[10:12], x[10:12] + bias)
    np.testing.assert_array_equal(np.delete(out, [10, 11]), np.delete(x, [10, 11]))


def test_wind_drag_system_applies_the_closed_form_force_at_the_com():
    from pydrake.multibody.tree import BodyIndex

    gust = dist.Gust(start_s=0.0, duration_s=2.0, peak_velocity_m_s=[0.0, 3.0, 0.0])
    wind = WindDrag(BodyIndex(1), [0.5, 0.0, 0.0], [gust], 0.01)
    ctx = wind.CreateDefaultContext()
    x = np.zeros(13)
    x[0] = 1.0
    x[10:13] = [0.2, 0.0, 0.0]
    wind.get_drone_state_input_port().FixValue(ctx, x)
    wind.get_turbulent_wind_input_port().FixValue(ctx, [0.05, -0.1, 0.02])
    ctx.SetTime(1.0)  # mid-gust
    (force,) = wind.get_spatial_forces_output_port().Eval(ctx)
    expected = dist.drag_force_N([0.55, 2.9, 0.02], [0.2, 0.0, 0.0], 0.01)
    np.testing.assert_allclose(force.F_Bq_W.translational(), expected)
    np.testing.assert_array_equal(force.F_Bq_W.rotational(), np.zeros(3))
    np.testing.assert_array_equal(force.p_BoBq_B, np.zeros(3))


def test_motor_scales_are_seeded_and_spread_as_asked():
    a = dist.motor_thrust_scales(0.03, 5)
    np.testing.assert_array_equal(a, dist.motor_thrust_scales(0.03, 5))
    assert not np.array_equal(a, dist.motor_thrust_scales(0.03, 6))
    np.testing.assert_array_equal(dist.motor_thrust_scales(0.0, 5), np.ones(4))
    many = np.concatenate([dist.motor_thrust_scales(0.03, s) for s in range(500)])
    assert np.std(many) == pytest.approx(0.03, rel=0.1)
    assert np.mean(many) == pytest.approx(1.0, abs=0.005)


def _hover(name, scales, gains=None, seconds=6.0):
    diagram = MakeFlightDiagram(vehicle_params(name), gains=gains, motor_thrust_scales=scales)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.get_input_port(0).FixValue(ctx, [0.0, 0.0, 0.0, 0.0])
    sim.Initialize()
    sim.AdvanceTo(seconds)
    return diagram.get_output_port(0).Eval(ctx)


@pytest.mark.parametrize("name", ["palm", "mini2"])
def test_the_trimmed_controller_hovers_in_place_with_mismatched_motors(name):
    scales = [1.05, 0.97, 0.94, 1.02]  # a 3-sigma set at 3 % spread
    x = _hover(name, scales)
    assert np.linalg.norm(x[4:6]) < 0.05  # within 5 cm of the start after 6 s
    assert x[6] == pytest.approx(1.0, abs=0.02)
    assert np.linalg.norm(x[10:13]) < 0.01
    # Without integral action the same motors fly the drone away.
    p = vehicle_params(name)
    no_integral = FlightControllerGains.for_vehicle(p)
    no_integral.attitude_integral_gain_1_s3 = 0.0
    no_integral.yaw_integral_gain_1_s3 = 0.0
    no_integral.velocity_z_integral_gain_1_s2 = 0.0
    drifting = _hover(name, scales, no_integral)
    assert np.linalg.norm(drifting[4:6]) > 5 * max(np.linalg.norm(x[4:6]), 0.01)


@pytest.mark.parametrize("bad, key", [
    (dict(velocity_drift_m_s_sqrt_s=-1.0), "velocity_drift_m_s_sqrt_s"),
    (dict(motor_thrust_spread=0.5), "motor_thrust_spread"),
    (dict(drift_update_period_s=0.0), "drift_update_period_s"),
    (dict(steady_wind_m_s=[1.0, 2.0]), "steady_wind_m_s"),
    (dict(gusts=[dist.Gust(duration_s=0.0)]), "gusts[0].duration_s"),
    (dict(turbulence_rms_m_s=-0.1), "turbulence_rms_m_s"),
    (dict(turbulence_rms_m_s=2.0), "turbulence_rms_m_s"),
    (dict(turbulence_vertical_fraction=float("nan")), "turbulence_vertical_fraction"),
    (dict(turbulence_time_s=0.0), "turbulence_time_s"),
    (dict(turbulence_update_period_s=-0.05), "turbulence_update_period_s"),
])
def test_bad_disturbances_name_the_key(bad, key):
    problems = dist.validate_disturbances(dist.Disturbances(**bad))
    assert [k for k, _ in problems] == [key]


@pytest.mark.parametrize("name", ["palm", "mini2"])
def test_hover_trim_makes_the_actual_wrench_exactly_the_weight(name):
    from aira_drake.vehicle.airframe import body_wrench_from_thrusts
    from aira_drake.vehicle.control import hover_trim_integral, rotor_thrusts_with_integral

    p = vehicle_params(name)
    gains = FlightControllerGains.for_vehicle(p)
    scales = np.array([1.04, 0.97, 0.95, 1.02])
    trim = hover_trim_integral(p, gains, scales)
    level = np.eye(3).tolist()
    commanded, nxt = rotor_thrusts_with_integral(p, gains, level, [0, 0, 0], [0, 0, 0],
                                                 [0, 0, 0], 0.0, 0.0, 9.81, trim, 0.02)
    thrust, torque = body_wrench_from_thrusts(p, scales * commanded)
    assert thrust == pytest.approx(p.mass_kg * 9.81, rel=1e-9)
    np.testing.assert_allclose(torque, 0.0, atol=1e-12)
    np.testing.assert_allclose(nxt, trim)  # no error: the integral stays put
    assert hover_trim_integral(p, gains, np.ones(4)) == [0.0, 0.0, 0.0, 0.0]


def test_the_defaults_are_the_realistic_drone_and_the_ideal_scenario_switches_it_off():
    from aira_drake.scenario import Scenario, load_scenario
    from systems.run.episode_runner import run_episode

    default = Scenario()
    assert default.disturbances.velocity_drift_m_s_sqrt_s > 0.0
    assert default.disturbances.motor_thrust_spread > 0.0
    assert default.disturbances.turbulence_rms_m_s > 0.0
    assert default.disturbances.ground_effect
    assert default.altimeter.enabled and default.reading_filter.enabled
    assert default.servo.play_deg > 0.0 and not default.camera.image.ideal
    ideal = load_scenario(Path(__file__).resolve().parents[2] / "scenes" / "scenarios"
                          / "ideal.yaml")
    d = ideal.disturbances
    assert (d.velocity_drift_m_s_sqrt_s, d.motor_thrust_spread, d.turbulence_rms_m_s) == (
        0.0, 0.0, 0.0)
    assert not (d.ground_effect or ideal.altimeter.enabled or ideal.reading_filter.enabled)
    assert ideal.servo.play_deg == 0.0 and ideal.camera.image.ideal
    result = run_episode(ideal)
    assert result.outcome == "landed" and result.landing_error_m < 0.05, result.summary_line()


def test_a_turbulent_episode_lands_and_still_air_leaves_the_wind_out():
    from aira_drake.scenario import Scenario
    from systems import diagram as names
    from systems.diagram import MakeLandingDiagram
    from systems.run.episode_runner import run_episode

    turbulent = Scenario(seed=2)  # the default LOS landing, turbulence on by default
    assert turbulent.disturbances.turbulence_rms_m_s > 0.0
    built = MakeLandingDiagram(turbulent)
    assert built.HasSubsystemNamed(names.TURBULENCE) and built.HasSubsystemNamed(names.WIND)
    result = run_episode(turbulent)
    assert result.outcome == "landed" and result.landing_error_m < 0.05, result.summary_line()
    # rms 0: still air, the Diagram of before turbulence (no wind path at all).
    still = Scenario(seed=2, disturbances=dist.Disturbances(turbulence_rms_m_s=0.0))
    built = MakeLandingDiagram(still)
    assert not built.HasSubsystemNamed(names.TURBULENCE)
    assert not built.HasSubsystemNamed(names.WIND)


def test_the_vehicle_alone_is_the_episodes_vehicle_without_the_sensing_chain():
    """systems.diagram.MakeVehicleDiagram (the benchmarks' comparison): the landing
    Diagram's vehicle subsystems, none of its light, sensors or guidance, and it flies."""
    from pydrake.common import RandomGenerator
    from pydrake.math import RigidTransform

    from aira_drake.scenario import Scenario
    from systems import diagram as names
    from systems.diagram import MakeLandingDiagram, MakeVehicleDiagram

    scenario = Scenario(seed=3)

    def subsystems(diagram):
        return {s.get_name() for s in diagram.GetSystems()}

    vehicle, landing = MakeVehicleDiagram(scenario), MakeLandingDiagram(scenario)
    assert {names.PLANT, names.CONTROLLER, names.WIND, names.TURBULENCE,
            names.ESTIMATOR} <= subsystems(vehicle) < subsystems(landing)
    for sensing in (names.TRANSPORT, names.PHOTODIODES, names.GUIDANCE, names.BULB):
        assert sensing not in subsystems(vehicle)
    simulator = Simulator(vehicle)
    context = simulator.get_mutable_context()
    vehicle.SetRandomContext(context, RandomGenerator(scenario.seed))
    plant = vehicle.GetSubsystemByName(names.PLANT)
    (body,) = plant.GetFloatingBaseBodies()
    plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(context), plant.get_body(body),
                          RigidTransform([0.0, 0.0, 1.0]))
    vehicle.get_input_port(0).FixValue(context, [0.0, 0.0, 0.5, 0.0])  # climb, m/s
    simulator.AdvanceTo(3.0)
    x = vehicle.GetOutputPort("drone_state").Eval(context)
    assert x[12] == pytest.approx(0.5, abs=0.05)  # vz, m/s: tracking the setpoint
    assert 2.0 < x[6] < 2.5, x[6]  # 1 m + 0.5 m/s for 3 s, less the motors' lag
