"""Crash detection: the drone's collision box against walls, ceiling and obstacles.

CrashWatch on its own (python-fcl, no Drake), then whole episodes: an ArPD rig whose
first motion runs into a box, a drone started against the box, and the default
los_hall landing, which must not crash.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from aira_drake.evaluation import episode
from aira_drake.vehicle import airframe as vehicle
from aira_drake.scene.geometry import FLOOR_LABEL, STATION_GLASS_LABEL, SceneGeometry
from aira_drake.scenario import Scenario
from aira_drake.scene.loading import load_scene
from aira_drake.scene.schema import Station
from systems.run.episode_runner import run_episode

ROOT = Path(__file__).resolve().parents[2]
CRASH_SCENE = ROOT / "tests" / "scenes" / "crash_box.yaml"
PALM_BOX_M = vehicle.vehicle_params("palm").collision_box_m  # [0.11, 0.11, 0.04] m
# The shelf of crash_box.yaml: x 0.25 .. 0.45, y -0.3 .. 0.3, z 0.85 .. 1.15 (m).
SHELF_LO, SHELF_HI = np.array([0.25, -0.3, 0.85]), np.array([0.45, 0.3, 1.15])


@pytest.fixture(scope="module")
def crash_geometry():
    return SceneGeometry.from_scene(load_scene(CRASH_SCENE))


def rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.standard_normal(4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def on_shelf_face(point, face_x=0.45, tol=0.02) -> bool:
    p = np.asarray(point)
    return (abs(p[0] - face_x) < tol and np.all(p[1:] > SHELF_LO[1:] - tol)
            and np.all(p[1:] < SHELF_HI[1:] + tol))


def test_geometry_labels_its_collision_solids(crash_geometry):
    labels = crash_geometry.collision_labels
    assert labels.count(FLOOR_LABEL) == 1 and labels.count("room.ceiling") == 1
    assert labels.count("room.walls") == 4
    assert "boxes[0]" in labels and STATION_GLASS_LABEL in labels
    # Ignoring labels changes the answer: the floor is the nearest solid of a box
    # resting on it, the two walls 1 m away the nearest of the others.
    X = np.eye(4)
    X[:3, 3] = [-2.0, -2.0, 0.02]
    box = episode.CrashWatch(crash_geometry, PALM_BOX_M)._shape
    assert crash_geometry.clearance(box, X)[0] == pytest.approx(0.0, abs=1e-3)
    d, p = crash_geometry.clearance(box, X, ignore=(FLOOR_LABEL,))
    assert d == pytest.approx(1.0 - 0.055, abs=1e-6)  # walls at x, y = -3 m
    assert p[0] == pytest.approx(-3.0) or p[1] == pytest.approx(-3.0)
    assert crash_geometry.in_collision(box, X)
    assert not crash_geometry.in_collision(box, X, ignore=(FLOOR_LABEL,))


def test_watch_reports_the_touched_point_and_ignores_floor_and_pad(crash_geometry):
    watch = episode.CrashWatch(crash_geometry, PALM_BOX_M)
    R = np.eye(3)
    # 3 cm into the shelf's east face: the contact point lies on that face.
    point = watch.contact_point(R, [0.475, 0.1, 1.0])
    assert point is not None and on_shelf_face(point, tol=1e-3)
    # Just clear of it (2 mm gap) and just touching (0.5 mm gap < CRASH_CLEARANCE_M).
    assert watch.contact_point(R, [0.45 + 0.055 + 0.002, 0.0, 1.0]) is None
    assert watch.contact_point(R, [0.45 + 0.055 + 0.0005, 0.0, 1.0]) is not None
    # Resting on the floor or on the pad's glass is a touchdown, not a crash ...
    assert watch.contact_point(R, [-1.5, 1.5, 0.02]) is None
    assert watch.contact_point(R, [0.0, 0.0, 0.10 + 0.02]) is None
    # ... the ceiling and the walls are crashes.
    ceiling = watch.contact_point(R, [-1.0, 1.0, 3.0 - 0.015])
    assert ceiling is not None and ceiling[2] == pytest.approx(3.0, abs=1e-3)
    wall = watch.contact_point(R, [2.96, 0.5, 1.0])
    assert wall is not None and wall[0] == pytest.approx(3.0, abs=1e-3)


def test_watch_skips_only_poses_it_has_proven_clear(crash_geometry):
    watch = episode.CrashWatch(crash_geometry, PALM_BOX_M)
    p0 = np.array([1.2, 0.0, 1.0])  # 0.75 m from the shelf's face, 0.695 m clearance
    assert watch.may_touch(p0)  # nothing known yet
    assert watch.contact_point(np.eye(3), p0) is None
    # Safe radius: 0.695 - (|half| - min half) - 1 mm = 0.695 - (0.0806 - 0.02) - 0.001.
    half = 0.5 * np.asarray(PALM_BOX_M)
    safe = 0.695 - (np.linalg.norm(half) - half.min()) - 1e-3
    assert not watch.may_touch(p0 + [-(safe - 0.005), 0.0, 0.0])
    assert watch.may_touch(p0 + [-(safe + 0.005), 0.0, 0.0])
    # Conservative: every pose the watch would skip is clear for any orientation.
    rng = np.random.default_rng(7)
    for _ in range(200):
        direction = rng.standard_normal(3)
        p = p0 + rng.uniform(0.0, safe) * direction / np.linalg.norm(direction)
        assert not watch.may_touch(p)
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = rotation(rng), p
        d, _ = crash_geometry.clearance(watch._shape, X, ignore=episode.REST_LABELS)
        assert d > episode.CRASH_CLEARANCE_M
    assert watch.checks == 1


def test_classify_outcome_puts_a_crash_first_and_results_carry_the_point():
    station = Station(position=[0.0, 0.0, 0.1])
    assert episode.classify_outcome(touched_down=True, p_touchdown_W=[0, 0, 0.1],
                                    station=station, lost=True,
                                    crash_point=[1.0, 0.0, 1.0]) == "crashed"
    assert episode.classify_outcome(touched_down=True, p_touchdown_W=[0, 0, 0.1],
                                    station=station, lost=False) == "landed"
    assert "crashed" in episode.OUTCOMES
    r = episode.EpisodeResult(
        outcome="crashed", landing_error_m=None, landing_time_s=None, sim_time_s=1.2,
        wall_time_s=0.1, setup_time_s=0.1, phases=[[0.0, "arpd"]],
        final_position_m=[0.5, 0, 1], start_position_m=[0.7, 0, 1], scene="s.yaml",
        rig="arpd3", vehicle="palm", seed=0, crash_point_m=[0.45, 0.0, 1.0])
    assert json.loads(r.to_json())["crash_point_m"] == [0.45, 0.0, 1.0]
    assert r.summary_line().startswith("crashed at [0.45, 0.00, 1.00]")


def test_arpd_flying_into_a_box_ends_crashed_at_its_face():
    # ArPD3 from 0.7 m east at 1 m heads straight for the light, into the shelf whose
    # east face (x = 0.45 m) is 0.25 m away.
    result = run_episode(Scenario(scene_file=str(CRASH_SCENE), rig="arpd3",
                                  start_name="east", duration_s=10.0, seed=0))
    assert result.outcome == "crashed"
    assert on_shelf_face(result.crash_point_m)
    # It stopped at the face: box centre one half-width (55 mm) east of it.
    assert result.final_position_m[0] == pytest.approx(0.45 + 0.055, abs=0.01)
    assert result.landing_error_m is None and result.sim_time_s < 5.0


def test_a_drone_started_against_a_box_crashes_at_once():
    result = run_episode(Scenario(scene_file=str(CRASH_SCENE), rig="arpd3",
                                  start=[0.47, 0.0, 1.0], duration_s=5.0, seed=0))
    assert result.outcome == "crashed"
    assert on_shelf_face(result.crash_point_m, tol=1e-3)
    assert result.sim_time_s == pytest.approx(0.0)


def test_the_default_landing_does_not_crash():
    result = run_episode(Scenario(scene_file=str(ROOT / "scenes" / "los_hall.yaml"),
                                  rig="aira", start=[3.0, 0.0, 1.1],
                                  start_yaw_deg=120.0, seed=1))
    assert result.outcome == "landed" and result.crash_point_m is None
    assert result.landing_error_m < 0.15
    assert math.isfinite(result.landing_time_s)
