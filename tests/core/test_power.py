"""Sensing power budgets (aira_drake.evaluation.power)."""

import numpy as np
import pytest

from aira_drake.evaluation import power


def test_each_draw_is_current_times_supply():
    assert power.OPT101.power_w == pytest.approx(120e-6 * 5.0)
    assert power.CAMERA_MODULE.power_w == pytest.approx(52e-3 * 3.3)
    for draw in (power.OPT101, power.ADS1115, power.SERVO_IDLE, power.SERVO_MOVING,
                 power.CAMERA_MODULE, power.SBC_IDLE, power.SBC_DETECTION_LOAD,
                 power.MCU_CAMERA):
        assert draw.source and draw.basis in ("datasheet", "third-party measurement",
                                              "estimate")


def test_photodiode_budget_counts_pds_adcs_and_the_servo_duty():
    b = power.photodiode_budget("x", 6, servo=True, servo_moving_fraction=0.25)
    expected = (6 * power.OPT101.power_w + 2 * power.ADS1115.power_w  # 4 inputs per ADC
                + power.SERVO_IDLE.power_w + 0.25 * power.SERVO_MOVING.power_w)
    assert b.total_w == pytest.approx(expected)
    assert b.power_of(power.OPT101) == pytest.approx(6 * power.OPT101.power_w)
    with pytest.raises(ValueError):
        power.photodiode_budget("x", 3, servo=True, servo_moving_fraction=1.5)


def test_photodiodes_need_far_less_than_the_camera_baselines():
    budgets = {b.method: b.total_w for b in power.sensing_budgets(0.2)}
    assert budgets["arpd3"] < 5e-3
    cameras = [w for name, w in budgets.items() if name.startswith("apriltag")]
    assert min(cameras) > 50 * budgets["arpd3"]


def test_servo_moving_fraction_of_a_ramp_and_hold():
    t = np.linspace(0.0, 10.0, 1001)
    tilt = np.where(t < 2.0, 0.5 * t, 1.0)  # 0.5 rad/s for 2 s of 10
    assert power.servo_moving_fraction(tilt, t) == pytest.approx(0.2, abs=0.01)
    assert power.servo_moving_fraction([0.0], [0.0]) == 0.0
