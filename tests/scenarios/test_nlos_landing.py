"""NLOS regression on the paper's five environments, with diffuse reflections on.

Reflections (3 bounces) are what light the openings: these episodes only work because
the walls re-emit the bulb's light (aira_drake.light.reflections.model), as in the paper.

With the default stack's interference band-pass shifting with the angle of incidence
(`filter_angle_shift: true`; off by default, aira_drake/scenario.py says why) the light
that comes through a door obliquely is lost:
test_the_filters_blue_shift_loses_the_light_through_env4s_door.
"""

from pathlib import Path

import numpy as np
import pytest

from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scenario import Scenario
from aira_drake.scene.loading import load_scene
from systems.run.episode_runner import run_episode, simulate_episode

REPO = Path(__file__).resolve().parents[2]
SEEDS = range(10)  # the paper deployed AIRA ten times per environment


def scenario(env, start, seed, scene=None, **receiver):
    return Scenario(scene_file=str(scene or REPO / "scenes" / f"nlos_env{env}.yaml"),
                    rig="aira", start_name=start, seed=seed, reflection_bounces=3,
                    duration_s=150.0, **receiver)


def successes(results, tolerance_m=0.15):
    return sum(r.outcome == "landed" and r.landing_error_m < tolerance_m for r in results)


def test_env2_entering_a_partially_open_space_lands_in_9_of_10():
    # On the realistic defaults 4 of 10 landed until the sweep took its heading from
    # the lobe (docs/guidance.md, "The lobe, not the whole turn"): the others crashed
    # at the entrance's south edge.
    results = [run_episode(scenario(2, "north", s)) for s in SEEDS]
    assert successes(results) >= 9, [r.summary_line() for r in results]


def near_line_of_sight(geometry, p_W, p_bulb_W, radius_m=0.3):
    """Whether the bulb is in direct sight from some point within radius_m of p_W."""
    offsets = np.array([[dx, dy, 0.0] for dx in np.linspace(-radius_m, radius_m, 7)
                        for dy in np.linspace(-radius_m, radius_m, 7)])
    points = p_W + offsets
    return bool(np.any(~geometry.occluded(points, np.broadcast_to(p_bulb_W, points.shape))))


def test_env4_through_a_door_lands_in_9_of_10_and_the_jump_fires_at_the_door():
    scene = load_scene(REPO / "scenes" / "nlos_env4.yaml")
    geometry = SceneGeometry.from_scene(scene)
    p_bulb = np.asarray(scene.emitters[0].position)
    results, jump_points = [], []
    for seed in SEEDS:
        result, logs = simulate_episode(scenario(4, "south", seed))
        results.append(result)
        t, x = logs["log_drone_state"]
        for t_jump in result.los_jumps_s:
            jump_points.append(np.array([np.interp(t_jump, t, x[i]) for i in (4, 5, 6)]))
    # On the realistic defaults (drift, altimeter bursts and their filter, servo play,
    # turbulence); before the clearance leg after a jump, drift cost three of ten.
    assert successes(results) >= 9, [r.summary_line() for r in results]
    # A jump means the drone has just come into sight of the bulb through the door: at
    # the detection time it is at the edge of the door's line-of-sight wedge in room B.
    assert jump_points, "the line-of-sight jump never fired in env4"
    for p in jump_points:
        assert p[0] > 5.05, p  # still in room B, beyond the wall
        assert near_line_of_sight(geometry, p, p_bulb), p
    # ... and from the start it was not.
    assert not near_line_of_sight(geometry, np.array(scene.starts["south"]), p_bulb)


def test_env5_turning_a_corner_lands_in_9_of_10():
    results = [run_episode(scenario(5, "far", s)) for s in SEEDS]
    assert successes(results) >= 9, [r.summary_line() for r in results]


def test_env1_near_starts_succeed():
    for start in ("p1", "p2"):
        result = run_episode(scenario(1, start, seed=1))
        assert result.outcome == "landed" and result.landing_error_m < 0.15, \
            result.summary_line()


@pytest.mark.xfail(strict=True, reason=(
    "issue 13: on the realistic defaults the east start (1 m from the south wall) "
    "crashes into that wall at (7.64, 0.0), 45.8 s in, during its fourth search: four "
    "searches that find no light (12 s of yaw sweep and 2 s of tilt sweep each) are "
    "flown on the drifting velocity estimate alone (session 13)"))
def test_env3_complete_nlos_ends_lost_or_timeout_without_a_crash():
    for start in ("north", "east"):
        result = run_episode(scenario(3, start, seed=1))
        assert result.outcome in ("lost", "timeout"), result.summary_line()


@pytest.mark.parametrize("start, yaw_deg", [([3.0, 0.0, 1.1], 120.0), ([0.0, -6.0, 1.1], 30.0)])
def test_the_jump_detector_never_fires_in_los_hall_with_reflections(start, yaw_deg):
    result = run_episode(Scenario(scene_file=str(REPO / "scenes" / "los_hall.yaml"),
                                  rig="aira", start=start, start_yaw_deg=yaw_deg, seed=1,
                                  reflection_bounces=3))
    assert result.outcome == "landed" and result.landing_error_m < 0.10
    assert result.los_jumps_s == []


def test_the_filters_blue_shift_loses_the_light_through_env4s_door():
    """The same flight as the regression above, behind the default stack (850/50 nm
    interference band-pass, 780 nm glass) with its angle dependence on: the light from
    the door reaches the photodiodes far off their normals, where the band-pass has
    moved below the bulb's 845 nm (a 45 deg ray keeps under 2 % of its normal-incidence
    weight), and the drone ends lost; bare photodiodes land from there (3 of 3 seeds,
    docs/sensing.md)."""
    from aira_drake.sensing.receiver import Receiver

    s = scenario(4, "south", 0, filter_angle_shift=True)
    receiver = Receiver.for_scenario(s, load_scene(REPO / "scenes" / "nlos_env4.yaml"))
    c45 = np.cos(np.radians(45.0))
    assert receiver.responses[0](np.array([c45]))[0] < 0.02 * c45
    result = run_episode(s)
    assert result.outcome == "lost", result.summary_line()
