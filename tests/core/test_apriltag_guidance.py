"""The camera baseline without Drake: tag image, intrinsics, guidance law, power figures."""

import dataclasses
import math

import numpy as np
import pytest

from aira_drake.guidance import apriltag_law as law
from aira_drake.sensing import apriltag_tag
from aira_drake.sensing import camera as cam
from aira_drake.guidance import rigs
from aira_drake.scenario import Scenario, load_scenario, validate_scenario
from aira_drake.typed_yaml import SceneError

P_BC = [0.0, 0.0, -0.021]
LEVEL = np.eye(3)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def seen(p_CT):
    return law.TagDetection(True, np.asarray(p_CT, float))


UNSEEN = law.TagDetection(False, np.zeros(3))


# --- Tag image ----------------------------------------------------------------------


def test_tag_image_is_decoded_by_the_detector_as_tag36h11_id_0():
    from pupil_apriltags import Detector

    image = np.full((300, 300), 255, np.uint8)
    tag = apriltag_tag.tag_image(cell_px=10)
    image[60:160, 110:210] = tag
    (found,) = Detector(families="tag36h11").detect(image)
    assert found.tag_id == 0 and found.hamming == 0
    np.testing.assert_allclose(found.center, [160.0, 110.0], atol=0.5)  # (x, y) px
    # The black square spans 8 of the 10 cells: its corners 1 cell inside the image.
    xs, ys = found.corners[:, 0], found.corners[:, 1]
    np.testing.assert_allclose([xs.min(), xs.max(), ys.min(), ys.max()],
                               [120, 200, 70, 150], atol=1.0)


def test_tag_cells_have_a_white_quiet_zone_and_a_black_border():
    cells = apriltag_tag.tag_cells()
    assert cells.shape == (10, 10)
    ring = np.r_[cells[0], cells[-1], cells[:, 0], cells[:, -1]]
    assert np.all(ring == 255)
    border = np.r_[cells[1, 1:-1], cells[-2, 1:-1], cells[1:-1, 1], cells[1:-1, -2]]
    assert np.all(border == 0)
    # tag36h11: 36 data bits, min Hamming distance 11: ids 0 and 1 differ in >= 11 cells.
    assert np.count_nonzero(cells != apriltag_tag.tag_cells(tag_id=1)) >= 11


def test_tag_sizes_follow_the_pad():
    assert apriltag_tag.tag_side_m([0.20, 0.25]) == pytest.approx(0.20)
    assert apriltag_tag.black_square_side_m([0.20, 0.25]) == pytest.approx(0.16)


def test_texture_file_is_a_png_of_the_tag(tmp_path):
    from PIL import Image

    path = apriltag_tag.tag_texture_path(cell_px=4, directory=tmp_path)
    image = np.asarray(Image.open(path))
    assert image.shape == (40, 40, 3)
    np.testing.assert_array_equal(image[:, :, 0], apriltag_tag.tag_image(cell_px=4))


# --- Camera -------------------------------------------------------------------------


def test_mini2_fov_splits_into_horizontal_and_vertical():
    params = cam.CameraParams()
    tan_w, tan_h = cam.half_fov_tangents(params)
    # Diagonal tangent is the hypotenuse, in the 4:3 ratio.
    assert math.hypot(tan_w, tan_h) == pytest.approx(math.tan(math.radians(41.5)))
    assert tan_w / tan_h == pytest.approx(4 / 3)
    assert math.degrees(2 * math.atan(tan_w)) == pytest.approx(70.6, abs=0.1)
    assert math.degrees(2 * math.atan(tan_h)) == pytest.approx(55.9, abs=0.1)
    fx, fy, cx, cy = cam.intrinsics(params)
    assert (cx, cy) == (160.0, 120.0) and fx == fy
    assert fx * tan_w == pytest.approx(160.0)  # the half width at the FOV's edge
    # On the 6.17 mm wide 1/2.3" sensor that is the Mini 2's ~4.5 mm lens (24 mm equiv.).
    assert cam.focal_length_mm(params) == pytest.approx(4.4, abs=0.15)


def test_r_bc_is_a_rotation_looking_down_with_the_nose_up_the_image():
    assert np.linalg.det(cam.R_BC) == pytest.approx(1.0)
    np.testing.assert_allclose(cam.R_BC @ cam.R_BC.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(cam.R_BC[:, 2], [0, 0, -1])  # optical axis down
    np.testing.assert_allclose(cam.R_BC[:, 1], [-1, 0, 0])  # image down = backwards


def test_bad_camera_fields_are_named():
    scenario = Scenario(rig="apriltag")
    scenario.camera.width_px = 330
    with pytest.raises(SceneError, match="camera"):
        validate_scenario(scenario)
    scenario = Scenario(rig="apriltag")
    scenario.apriltag.descend_speed_m_s = 0.0
    with pytest.raises(SceneError, match="apriltag.*descend_speed_m_s"):
        validate_scenario(scenario)


def test_camera_and_law_are_set_from_scenario_yaml(tmp_path):
    f = tmp_path / "tag.yaml"
    f.write_text("rig: apriltag\ncamera: {width_px: 160, frame_rate_hz: 10}\n"
                 "apriltag: {lost_after_s: 3.0}\n")
    scenario = load_scenario(f)
    assert scenario.camera.width_px == 160 and scenario.camera.frame_rate_hz == 10
    assert scenario.apriltag.lost_after_s == 3.0
    assert cam.intrinsics(scenario.camera)[2:] == (80.0, 60.0)
    f.write_text("rig: apriltag\ncamera: {widht_px: 160}\n")
    with pytest.raises(SceneError, match="camera.widht_px"):
        load_scenario(f)


def test_apriltag_rig_has_no_photodiodes():
    rig = rigs.make_rig("apriltag")
    assert rig.law == "apriltag" and rig.mounts == []
    rigs.validate_rig(rig)
    with pytest.raises(ValueError, match="no photodiodes"):
        rigs.validate_rig(dataclasses.replace(rig, mounts=rigs.make_rig("spd").mounts))


# --- Guidance law -------------------------------------------------------------------


def test_tag_position_in_h_for_a_level_drone_with_yaw():
    # Tag 0.3 m ahead and 0.1 m to the left of the lens, 1 m below it.
    p_BT = np.array([0.3, 0.1, -1.0 - 0.021])
    p_CT = cam.R_BC.T @ (p_BT - P_BC)
    for yaw in (0.0, 1.0, -2.5):
        p_HT = law.tag_position_H(p_CT, rot_z(yaw), P_BC)
        np.testing.assert_allclose(p_HT, p_BT, atol=1e-12)  # H is B when level


def test_tag_position_in_h_removes_roll():
    # The tag straight below the CoM; the drone rolled 5 deg: the camera sees it off
    # axis, the law must still find it below.
    R_WB = rot_z(0.7) @ rot_x(math.radians(5.0))
    p_WT = np.array([0.0, 0.0, -1.0])  # relative to the CoM, in W
    p_BT = R_WB.T @ p_WT
    p_CT = cam.R_BC.T @ (p_BT - np.asarray(P_BC))
    assert np.linalg.norm(p_CT[:2]) > 0.08  # ~tan(5 deg) m off the optical axis
    p_HT = law.tag_position_H(p_CT, R_WB, P_BC)
    np.testing.assert_allclose(p_HT, [0.0, 0.0, -1.0], atol=1e-12)


def test_centring_velocity_is_proportional_then_clipped():
    params = law.AprilTagGuidanceParams()
    gain = params.centring_gain_1_s
    np.testing.assert_allclose(law.centring_velocity([0.1, -0.05], params),
                               [0.1 * gain, -0.05 * gain])
    v = law.centring_velocity([3.0, 4.0], params)
    assert np.linalg.norm(v) == pytest.approx(params.max_speed_m_s)
    np.testing.assert_allclose(v / np.linalg.norm(v), [0.6, 0.8])


def p_CT_for(offset_H_xy, height_m, yaw=0.0):
    """Camera-frame tag position for a level drone `height_m` above the tag's plane."""
    p_HT = np.array([offset_H_xy[0], offset_H_xy[1], -height_m])
    return cam.R_BC.T @ (p_HT - np.asarray(P_BC))


def step(state, detection, t, altitude=1.0, params=law.AprilTagGuidanceParams()):
    return law.apriltag_step(params, state, detection, LEVEL, P_BC, altitude, t)


def test_phases_search_centre_descend_commit_landed():
    params = law.AprilTagGuidanceParams()
    state = law.AprilTagState()
    state, cmd = step(state, UNSEEN, 0.0)
    assert cmd.phase == "search" and np.all(cmd.v_H == 0)
    state, cmd = step(state, seen(p_CT_for([0.5, 0.0], 1.0)), 0.1)
    assert cmd.phase == "centre"
    np.testing.assert_allclose(cmd.v_H, [params.max_speed_m_s, 0.0, 0.0], atol=1e-12)
    state, cmd = step(state, seen(p_CT_for([0.02, 0.01], 1.0)), 0.2)
    assert cmd.phase == "descend"
    assert cmd.v_H[2] == pytest.approx(-params.descend_speed_m_s)
    np.testing.assert_allclose(cmd.v_H[:2], [0.02, 0.01], atol=1e-12)  # still centring
    state, cmd = step(state, seen(p_CT_for([0.01, 0.0], 0.25)), 0.3, altitude=0.3)
    assert cmd.phase == "commit" and np.all(cmd.v_H[:2] == 0)
    state, cmd = step(state, UNSEEN, 0.4, altitude=0.2)  # blind: no search, no loss
    assert cmd.phase == "commit"
    state, cmd = step(state, UNSEEN, 10.0, altitude=0.04)
    assert cmd.phase == "landed" and cmd.v_H[2] < 0


def test_descend_returns_to_centre_when_the_offset_grows():
    params = law.AprilTagGuidanceParams()
    state, _ = step(law.AprilTagState(), seen(p_CT_for([0.0, 0.0], 1.0)), 0.0)
    assert state.phase == "descend"
    # Within the hysteresis band: keep descending.
    state, cmd = step(state, seen(p_CT_for([2 * params.centred_radius_m, 0.0], 0.9)), 0.1)
    assert cmd.phase == "descend"
    state, cmd = step(state, seen(p_CT_for([4 * params.centred_radius_m, 0.0], 0.8)), 0.2)
    assert cmd.phase == "centre" and cmd.v_H[2] == 0.0


def test_lost_after_the_timeout_without_a_detection():
    params = law.AprilTagGuidanceParams(lost_after_s=2.0)
    state = law.AprilTagState()
    state, _ = step(state, seen(p_CT_for([0.4, 0.0], 1.0)), 1.0, params=params)
    for t in (1.5, 2.9):  # out of view: hover and wait
        state, cmd = step(state, UNSEEN, t, params=params)
        assert cmd.phase == "search" and np.all(cmd.v_H == 0)
    state, cmd = step(state, UNSEEN, 3.0, params=params)
    assert cmd.phase == "lost"
    state, cmd = step(state, seen(p_CT_for([0.0, 0.0], 1.0)), 3.1, params=params)
    assert cmd.phase == "lost"  # terminal


def test_step_does_not_change_its_inputs():
    state = law.AprilTagState()
    p_CT = p_CT_for([0.3, 0.2], 1.0)
    detection = seen(p_CT.copy())
    new_state, _ = step(state, detection, 0.5)
    assert state == law.AprilTagState() and new_state is not state
    np.testing.assert_array_equal(detection.p_CT, p_CT)


def test_detection_from_port_vector():
    d = law.TagDetection.from_vector([1.0, 0.1, 0.2, 0.9])
    assert d.visible and list(d.p_CT) == [0.1, 0.2, 0.9]
    assert not law.TagDetection.from_vector(np.zeros(4)).visible


# --- The law as a Drake system --------------------------------------------------------


def test_guidance_system_steers_towards_a_fixed_detection():
    from pydrake.systems.analysis import Simulator

    from aira_drake.scene.schema import Scene, Station
    from systems.guidance.apriltag_guidance import AprilTagGuidance

    scene = Scene(station=Station())
    guide = AprilTagGuidance(law.AprilTagGuidanceParams(), 15.0, P_BC, scene)
    context = guide.CreateDefaultContext()
    guide.set_params(context, law.AprilTagGuidanceParams(max_speed_m_s=0.2))
    # Level drone, yaw 0, 1.1 m up; the tag 0.5 m ahead of it (+x in H).
    x = np.zeros(13)
    x[0] = 1.0
    x[4:7] = [-0.5, 0.0, 1.1]
    guide.get_drone_state_input_port().FixValue(context, x)
    guide.get_detection_input_port().FixValue(
        context, np.r_[1.0, p_CT_for([0.5, 0.0], 1.0)])
    Simulator(guide, context).AdvanceTo(0.1)
    assert guide.phase_names[int(guide.get_phase_output_port().Eval(context)[0])] == "centre"
    np.testing.assert_allclose(guide.get_setpoint_output_port().Eval(context),
                               [0.2, 0.0, 0.0, 0.0], atol=1e-12)
    assert guide.law_state(context).last_seen_s == pytest.approx(1 / 15.0)
    assert guide.altitude_m(x[4:7]) == pytest.approx(1.1)  # off the pad: above the floor
    assert guide.altitude_m([0.0, 0.0, 1.1]) == pytest.approx(1.1 - Station().position[2])
    # The shared interface of both laws: the camera law has nothing to report.
    from aira_drake.guidance.law_interface import GuidanceReport

    assert guide.law_report(context) == GuidanceReport()
