"""Regression on scenes: whole landing episodes in the Drake Diagram."""

import math
from pathlib import Path

import numpy as np
import pytest

from aira_drake.scenario import Scenario
from aira_drake.typed_yaml import SceneError
from systems.run.episode_runner import run_episode, simulate_episode

REPO = Path(__file__).resolve().parents[2]
HALL = str(REPO / "scenes" / "los_hall.yaml")
OPEN_GROUND = str(REPO / "tests" / "scenes" / "open_ground.yaml")


def land(rig, start, yaw_deg=0.0, seed=7, scene=HALL, **kw):
    return run_episode(Scenario(scene_file=scene, rig=rig, start=list(start),
                                start_yaw_deg=yaw_deg, seed=seed, **kw))


@pytest.mark.parametrize("distance_m, height_m, bearing_deg, yaw_deg", [
    (1.0, 1.1, 0.0, 90.0), (3.0, 1.0, 120.0, -30.0), (6.0, 1.2, 200.0, 10.0),
    (10.0, 1.1, 300.0, 170.0)])
def test_aira_lands_within_10_cm_in_los_hall(distance_m, height_m, bearing_deg, yaw_deg):
    b = math.radians(bearing_deg)
    start = [distance_m * math.cos(b), distance_m * math.sin(b), height_m]
    result = land("aira", start, yaw_deg)
    assert result.outcome == "landed", result.summary_line()
    assert result.landing_error_m < 0.10
    assert result.los_jumps_s == []  # no line-of-sight jump in line of sight
    phases = [name for _, name in result.phases]
    # The paper's order: sweep yaw, sweep tilt, advance, array (ArPD) leg, descend.
    order = [phases.index(p) for p in ("yaw_sweep", "tilt_sweep", "advance", "arpd",
                                       "descend")]
    assert order == sorted(order), phases


@pytest.mark.parametrize("rig, start", [("arpd3", [0.5, 0.0, 1.1]),
                                        ("arpd6", [0.0, -0.8, 1.1]),
                                        ("arpd4", [-0.4, 0.4, 1.0])])
def test_photodiode_arrays_land_within_10_cm_near_the_pad(rig, start):
    result = land(rig, start)
    assert result.outcome == "landed", result.summary_line()
    assert result.landing_error_m < 0.10
    # 45 s: on the realistic drone the drift can stop the descent for a re-centring
    # (arpd6 from 0.8 m: 32 s); on the ideal one these land in under 20 s.
    assert result.landing_time_s < 45.0


def test_the_dji_mini_2_lands_with_the_paper_arpd6_rig():
    # The paper flew ArPD6 on a DJI Mini 2 (section "Line of Sight Evaluation").
    result = land("arpd6", [0.8, 0.0, 1.0], vehicle="mini2")
    assert result.outcome == "landed", result.summary_line()
    assert result.landing_error_m < 0.10 and result.vehicle == "mini2"


def test_a_vehicle_and_a_rig_written_only_in_yaml_fly():
    # Neither is in the package: a 70 g airframe and a wider AIRA layout, files only.
    vehicle_file = str(REPO / "tests" / "scenes" / "vehicle_70g.yaml")
    rig_file = str(REPO / "tests" / "scenes" / "rig_aira_wide.yaml")
    result = land(rig_file, [2.0, 0.5, 1.1], seed=3, vehicle=vehicle_file)
    assert result.outcome == "landed", result.summary_line()
    assert result.landing_error_m < 0.10
    assert (result.rig, result.vehicle) == (rig_file, vehicle_file)


def test_aira3d_descends_on_its_approach_and_lands():
    # From 3 m: aira advances at 1.1 m and starts the array leg there; aira3d glides
    # once the bulb shows below and starts it near its glide floor (0.9 m).
    start = [3.0 * math.cos(math.radians(30.0)), 3.0 * math.sin(math.radians(30.0)), 1.1]
    heights = {}
    for rig in ("aira", "aira3d"):
        result, logs = simulate_episode(Scenario(scene_file=HALL, rig=rig, start=start,
                                                 seed=5))
        assert result.outcome == "landed", result.summary_line()
        assert result.landing_error_m < 0.10
        t, x = logs["log_drone_state"]
        t_arpd = next(t0 for t0, phase in result.phases if phase == "arpd")
        heights[rig] = float(np.interp(t_arpd, t, x[6]))
    assert heights["aira"] > 1.05 and heights["aira3d"] < 0.97, heights


def test_far_beyond_range_ends_lost_without_moving_away():
    result = land("aira", [60.0, 0.0, 1.2], scene=OPEN_GROUND, duration_s=120.0)
    assert result.outcome in ("lost", "timeout"), result.summary_line()
    assert result.landing_error_m is None
    assert np.linalg.norm(np.subtract(result.final_position_m[:2], [60.0, 0.0])) < 1.0


def test_bulb_off_ends_lost():
    result = land("aira", [3.0, 0.0, 1.1], bulb_power_scale=0.0, duration_s=120.0)
    assert result.outcome in ("lost", "timeout"), result.summary_line()
    assert result.landing_time_s is None


def test_same_seed_same_episode_and_seed_matters():
    a = land("arpd3", [0.5, 0.1, 1.1], seed=11)
    b = land("arpd3", [0.5, 0.1, 1.1], seed=11)
    c = land("arpd3", [0.5, 0.1, 1.1], seed=12)
    assert a.final_position_m == b.final_position_m
    assert a.phases == b.phases and a.landing_time_s == b.landing_time_s
    assert a.final_position_m != c.final_position_m


def test_start_outside_the_room_is_a_clear_error():
    with pytest.raises(SceneError, match="start"):
        land("aira", [40.0, 0.0, 1.1])
