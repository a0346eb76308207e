"""Photodiode rig geometry (aira_drake.guidance.rigs)."""

import itertools
import math

import numpy as np
import pytest

from aira_drake.guidance import rigs


def horizontal(p):
    return np.asarray(p, float)[..., :2]


def test_aira_is_an_equilateral_triangle_with_the_motorized_pd_in_front():
    rig = rigs.make_rig("aira")
    assert rig.law == "aira" and len(rig.mounts) == 3
    p = horizontal([m.p_BP for m in rig.mounts])
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), 0.04, atol=1e-12)  # circumradius
    sides = [np.linalg.norm(p[i] - p[j]) for i, j in itertools.combinations(range(3), 2)]
    np.testing.assert_allclose(sides, 0.04 * math.sqrt(3), atol=1e-12)  # equilateral
    motorized = [i for i, m in enumerate(rig.mounts) if m.motorized]
    assert motorized == [0]
    np.testing.assert_allclose(p[0], [0.04, 0.0], atol=1e-12)  # front, on +x
    _, n_B = rigs.photodiode_frames_B(rig, 0.3)
    np.testing.assert_allclose(n_B[1:], [[0, 0, -1], [0, 0, -1]], atol=1e-12)


@pytest.mark.parametrize("n", [2, 3, 6, 16])
def test_arpd_n_is_evenly_spaced_on_a_4_cm_circle_facing_down(n):
    rig = rigs.make_rig(f"arpd{n}")
    assert rig.law == "arpd" and len(rig.mounts) == n
    p_BP, n_B = rigs.photodiode_frames_B(rig, 0.7)  # tilt is irrelevant: none motorized
    np.testing.assert_allclose(np.linalg.norm(p_BP[:, :2], axis=1), 0.04, atol=1e-12)
    az = np.unwrap(np.arctan2(p_BP[:, 1], p_BP[:, 0]))
    np.testing.assert_allclose(np.diff(az), 2 * math.pi / n, atol=1e-12)
    np.testing.assert_allclose(p_BP[:, :2].mean(axis=0), 0.0, atol=1e-12)  # centred on CoM
    np.testing.assert_allclose(n_B, np.tile([0.0, 0.0, -1.0], (n, 1)), atol=1e-12)


def test_motorized_normal_goes_from_forward_to_down():
    rig = rigs.make_rig("mpd")
    assert rig.mounts[0].motorized
    expected = {0.0: [1, 0, 0], math.pi / 2: [0, 0, -1],
                math.pi / 4: [math.sqrt(0.5), 0, -math.sqrt(0.5)]}
    for tilt, n in expected.items():
        np.testing.assert_allclose(rigs.photodiode_frames_B(rig, tilt)[1][0], n, atol=1e-12)


def test_motorized_normal_tilts_in_the_plane_of_its_mount():
    # A motorized PD on the left (+y) faces +y at tilt 0 and down at 90 deg.
    mount = rigs.PhotodiodeMount("left", [0.0, 0.04, -0.02], [1.0, 0.0, 0.0], motorized=True)
    rig = rigs.Rig("custom", "mpd", [mount])
    np.testing.assert_allclose(rigs.photodiode_frames_B(rig, 0.0)[1][0], [0, 1, 0], atol=1e-12)
    n = rigs.photodiode_frames_B(rig, 0.5)[1][0]
    np.testing.assert_allclose(n, [0.0, math.cos(0.5), -math.sin(0.5)], atol=1e-12)


def test_spd_is_one_fixed_pd_forward_tilted_45_deg():
    rig = rigs.make_rig("spd")
    assert rig.law == "spd" and len(rig.mounts) == 1 and not rig.mounts[0].motorized
    p_BP, n_B = rigs.photodiode_frames_B(rig, 1.2)
    np.testing.assert_allclose(p_BP[0, :2], [0.04, 0.0], atol=1e-12)
    np.testing.assert_allclose(n_B[0], [math.sqrt(0.5), 0.0, -math.sqrt(0.5)], atol=1e-12)


def test_radius_and_normalisation():
    rig = rigs.make_rig("arpd4", radius_m=0.1)
    p_BP, _ = rigs.photodiode_frames_B(rig, 0.0)
    np.testing.assert_allclose(np.linalg.norm(p_BP[:, :2], axis=1), 0.1)
    odd = rigs.Rig("odd", "arpd", [rigs.PhotodiodeMount("a", [0.04, 0, 0], [0, 0, -3.0]),
                                   rigs.PhotodiodeMount("b", [-0.04, 0, 0], [0, 2.0, -2.0])])
    _, n_B = rigs.photodiode_frames_B(odd, 0.0)
    np.testing.assert_allclose(np.linalg.norm(n_B, axis=1), 1.0)
    np.testing.assert_allclose(n_B[1], [0, math.sqrt(0.5), -math.sqrt(0.5)])


@pytest.mark.parametrize("name", ["arpd1", "arpd", "ArPD3", "camera", ""])
def test_unknown_rigs_are_rejected_with_the_valid_names(name):
    with pytest.raises(ValueError,
                       match="valid rigs: aira, aira3d, spd, mpd, arpd3, arpd6, arpdN"):
        rigs.make_rig(name)


def test_validate_rig_rejects_rigs_the_law_cannot_fly():
    front = rigs.PhotodiodeMount("f", [0.04, 0, 0], [1, 0, 0], motorized=True)
    down = rigs.PhotodiodeMount("d", [-0.04, 0, 0], [0, 0, -1])
    with pytest.raises(ValueError, match="one motorized PD"):
        rigs.validate_rig(rigs.Rig("x", "aira", [front, down]))
    with pytest.raises(ValueError, match="exactly one PD"):
        rigs.validate_rig(rigs.Rig("x", "mpd", [front, down]))
    with pytest.raises(ValueError, match="at least two fixed"):
        rigs.validate_rig(rigs.Rig("x", "arpd", [front, down]))
    for name in ("aira", "mpd", "spd", "arpd3", "arpd6"):
        rigs.validate_rig(rigs.make_rig(name))
