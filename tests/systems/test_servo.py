"""Tilt servo: the pure step and the LeafSystem alone."""

import math

import pytest

from aira_drake.sensing.servo import ServoParams, servo_step


def test_first_order_response_reaches_63_percent_at_tau():
    params = ServoParams(max_rate_rad_s=1e6, time_constant_s=0.05)
    tilt, dt = 0.0, 0.001
    for _ in range(50):
        tilt = servo_step(tilt, 0.5, dt, params)
    assert tilt == pytest.approx(0.5 * (1 - math.exp(-1)), rel=1e-9)


def test_rate_and_angle_limits():
    params = ServoParams(max_rate_rad_s=2.0, time_constant_s=1e-4)
    assert servo_step(0.0, 1.0, 0.01, params) == pytest.approx(0.02)
    assert servo_step(1.55, 3.0, 0.1, params) == pytest.approx(math.pi / 2)
    assert servo_step(0.01, -1.0, 0.1, params) == 0.0


def test_tilt_servo_system_alone():
    from pydrake.systems.analysis import Simulator

    from systems.sensors.servo import TiltServo

    servo = TiltServo(ServoParams(max_rate_rad_s=1.0, update_rate_hz=100.0, play_deg=0.0))
    context = servo.CreateDefaultContext()
    servo.get_command_input_port().FixValue(context, [math.pi / 2])
    assert servo.get_tilt_output_port().Eval(context)[0] == 0.0
    Simulator(servo, context).AdvanceTo(0.5)
    # Rate-limited to 1 rad/s: updates at t = 0, 0.01, ..., 0.49 give 50 x 0.01 rad.
    assert servo.get_tilt_output_port().Eval(context)[0] == pytest.approx(0.50, abs=1e-9)
    servo.set_params(context, ServoParams(max_rate_rad_s=100.0, time_constant_s=0.01,
                                         play_deg=0.0))
    Simulator(servo, context).AdvanceTo(1.0)
    assert servo.get_tilt_output_port().Eval(context)[0] == pytest.approx(math.pi / 2, abs=1e-6)


def test_play_holds_the_output_until_the_input_crosses_the_band():
    from aira_drake.sensing.servo import play_step

    out = 0.0
    for x in (0.5, 1.0):  # dragged up at the band's upper edge
        out = play_step(out, x, 0.2)
    assert out == pytest.approx(0.9)
    assert play_step(out, 0.82, 0.2) == pytest.approx(0.9)  # reversal inside the band
    assert play_step(out, 0.6, 0.2) == pytest.approx(0.7)  # dragged down


def test_servo_with_play_and_jitter_lags_reversals_and_reports_its_motor():
    from pydrake.systems.analysis import Simulator

    from systems.sensors.servo import TiltServo

    params = ServoParams(time_constant_s=1e-3, play_deg=2.0, jitter_deg=0.5)
    servo = TiltServo(params)
    context = servo.CreateDefaultContext()
    servo.get_command_input_port().FixValue(context, [math.radians(40.0)])
    servo.get_jitter_noise_input_port().FixValue(context, [0.0])
    simulator = Simulator(servo, context)
    simulator.AdvanceTo(0.5)
    tilt = servo.get_tilt_output_port().Eval(context)[0]
    estimate = servo.get_tilt_estimate_output_port().Eval(context)[0]
    assert math.degrees(estimate) == pytest.approx(40.0, abs=1e-6)
    assert math.degrees(tilt) == pytest.approx(39.0, abs=1e-6)  # half the play below
    servo.get_command_input_port().FixValue(context, [math.radians(39.5)])
    simulator.AdvanceTo(1.0)  # a 0.5 deg reversal stays inside the play
    assert math.degrees(servo.get_tilt_output_port().Eval(context)[0]) == pytest.approx(39.0)
    servo.get_jitter_noise_input_port().FixValue(context, [1.0])
    simulator.AdvanceTo(1.5)
    assert math.degrees(servo.get_tilt_output_port().Eval(context)[0]) == pytest.approx(39.5)
