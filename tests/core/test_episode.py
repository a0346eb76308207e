"""Episode records and outcomes as pure functions on logged data."""

import json
import math

import numpy as np
import pytest

from aira_drake.evaluation import episode
from aira_drake import frames
from aira_drake.scene.schema import Room, Scene, Station


def test_phase_changes_reports_each_change_once():
    t = np.arange(6) * 0.5
    idx = np.array([0, 0, 2, 2, 1, 2])
    assert episode.phase_changes(t, idx, ["a", "b", "c"]) == [
        [0.0, "a"], [1.0, "c"], [2.0, "b"], [2.5, "c"]]


def test_on_pad_uses_the_pad_rectangle_and_its_yaw():
    station = Station(position=[1.0, 2.0, 0.1], pad_size=[0.20, 0.25])
    assert episode.on_pad([1.09, 2.12, 0.2], station)
    assert not episode.on_pad([1.11, 2.0, 0.2], station)
    assert not episode.on_pad([1.0, 2.13, 0.2], station)
    turned = Station(position=[0.0, 0.0, 0.1], pad_size=[0.20, 0.25], yaw_deg=90.0)
    assert episode.on_pad([0.12, 0.0, 0.2], turned)
    assert not episode.on_pad([0.0, 0.12, 0.2], turned)


def test_height_above_support_is_over_the_glass_on_the_pad_else_the_floor():
    station = Station(position=[1.0, 2.0, 0.1], pad_size=[0.20, 0.25])
    room = Room(min=[-5.0, -5.0, -0.5], max=[5.0, 5.0, 3.0])
    scene = Scene(room=room, station=station)
    assert episode.height_above_support_m([1.05, 2.1, 1.1], scene) == 1.1 - 0.1
    assert episode.height_above_support_m([1.2, 2.0, 1.1], scene) == 1.1 - (-0.5)
    assert episode.height_above_support_m([0.0, 0.0, 0.7], Scene()) == 0.7  # no room: z = 0


def test_classify_outcome_never_calls_a_miss_landed():
    station = Station(position=[0.0, 0.0, 0.1])
    kw = dict(station=station, lost=False)
    assert episode.classify_outcome(touched_down=True, p_touchdown_W=[0.05, 0, 0], **kw) == "landed"
    assert episode.classify_outcome(touched_down=True, p_touchdown_W=[0.5, 0, 0], **kw) == "off_pad"
    assert episode.classify_outcome(touched_down=False, p_touchdown_W=None, **kw) == "timeout"
    assert episode.classify_outcome(touched_down=False, p_touchdown_W=None, station=station,
                                    lost=True) == "lost"


def test_landing_error_is_horizontal_distance_to_pad_centre():
    station = Station(position=[1.0, -1.0, 0.1])
    assert episode.landing_error_m([1.03, -0.96, 5.0], station) == pytest.approx(0.05)


def test_result_json_has_the_public_fields():
    r = episode.EpisodeResult(
        outcome="landed", landing_error_m=0.04, landing_time_s=12.5, sim_time_s=12.8,
        wall_time_s=0.2, setup_time_s=0.5, phases=[[0.0, "yaw_sweep"]],
        final_position_m=[0, 0, 0.12], start_position_m=[3, 0, 1.1], scene="los_hall.yaml",
        rig="aira", vehicle="palm", seed=1)
    data = json.loads(r.to_json())
    for key in ("outcome", "landing_error_m", "landing_time_s", "sim_time_s",
                "wall_time_s", "setup_time_s", "phases"):
        assert key in data
    assert r.real_time_factor == pytest.approx(64.0)
    assert "4.0 cm" in r.summary_line()


def test_quaternion_rotation_and_yaw_match_drake():
    from pydrake.math import RollPitchYaw, RotationMatrix

    rng = np.random.default_rng(3)
    for _ in range(5):
        rpy = rng.uniform(-1, 1, 3)
        R = RotationMatrix(RollPitchYaw(rpy))
        q = R.ToQuaternion()
        ours = frames.rotation_from_quaternion_wxyz([q.w(), q.x(), q.y(), q.z()])
        np.testing.assert_allclose(ours, R.matrix(), atol=1e-12)
    R = RotationMatrix.MakeZRotation(2.5).matrix()
    assert frames.yaw_from_rotation(R) == pytest.approx(2.5)
    v_H = frames.heading_velocity(np.array([0.0, 1.0, 0.2]), math.pi / 2)
    np.testing.assert_allclose(v_H, [1.0, 0.0, 0.2], atol=1e-12)


def test_yaw_from_quaternion_matches_the_rotation_matrix():
    from pydrake.math import RollPitchYaw, RotationMatrix

    for rpy in ([0.1, -0.2, 2.9], [0.0, 0.0, -1.0], [0.3, 0.4, 0.5]):
        R = RotationMatrix(RollPitchYaw(rpy))
        q = R.ToQuaternion()
        assert frames.yaw_from_quaternion_wxyz([q.w(), q.x(), q.y(), q.z()]) == pytest.approx(
            frames.yaw_from_rotation(R.matrix()), abs=1e-12)
