"""The camera baseline's guidance law: AprilTag pose in, velocity setpoint out. Pure numpy.

The paper's vision baseline lands a DJI Mini 2 on an AprilTag seen by its downward
camera (section "Line of Sight Evaluation": 8.3 s, 9.4 cm in its operating range,
which ends 0.6 m from the station at 1 m height). The paper does not describe its law;
this one is the usual visual-servo landing: centre over the tag, then descend.

Phases (APRILTAG_PHASES):

- ``search``: no tag in view (from the start, or the tag was lost from view): hover in
  place, hoping it reappears. After ``lost_after_s`` without a detection: ``lost``.
  Hovering rather than a search pattern keeps the baseline the paper's: a camera that
  sees the tag only inside its footprint (its "rectangular operating range").
- ``centre``: fly horizontally towards the point above the tag (P law, speed clipped),
  altitude held. Horizontal offset under ``centred_radius_m``: ``descend``.
- ``descend``: descend at ``descend_speed_m_s`` while centring. Offset over
  ``descend_exit_factor`` x the radius: back to ``centre``. Camera closer to the tag
  than ``commit_distance_m``: ``commit``.
- ``commit``: close to the pad the tag overfills the view and detection stops, so the
  last metres are flown blind: straight down, horizontal velocity zero.
- ``landed``: altimeter within ``landed_altitude_m`` of the surface; keep pressing
  down (the episode runner detects the rest). Terminal.
- ``lost``: hover. Terminal; the episode ends as lost.

Frames: the detection is the tag centre in the camera frame C (aira_drake.sensing.camera). The
law turns it into the heading frame H (yaw-aligned, z up) with the drone's attitude
R_WB (from its IMU), so roll and pitch do not read as offsets.
"""

import dataclasses
import math

import numpy as np

from aira_drake.sensing.camera import R_BC

APRILTAG_PHASES: tuple[str, ...] = ("search", "centre", "descend", "commit", "landed",
                                    "lost")
TERMINAL_PHASES: tuple[str, ...] = ("landed", "lost")


@dataclasses.dataclass
class AprilTagGuidanceParams:
    """Tuning of the camera law, for a drone at about 1 m over the tag."""

    # 1/s, centring gain on the horizontal offset: with the flight controller's ~0.3 s
    # velocity loop, 1/s settles in ~4 s without overshoot (the ArPD law's 0.8/s, a bit
    # stiffer because a tag position is measured, not estimated from a gradient).
    centring_gain_1_s: float = 1.0
    max_speed_m_s: float = 0.3  # m/s, horizontal clip (as the ArPD law's centring speed)
    # m, offset under which the descent starts: a quarter of the 16 cm black square.
    centred_radius_m: float = 0.04
    descend_exit_factor: float = 3.0  # offset > factor * radius: stop descending
    # m/s, ~3.5 s from 1 m: the same as the photodiode laws' final descent.
    descend_speed_m_s: float = 0.25
    # m, camera-to-tag distance below which the descent is blind: the 20 cm tag image
    # fills the 56 deg vertical FOV at 0.19 m; 0.3 m leaves a margin while the tag is
    # still whole in view.
    commit_distance_m: float = 0.3
    landed_altitude_m: float = 0.05  # m, CoM above the surface: skids about to touch
    lost_after_s: float = 5.0  # s, no detection this long: lost


def validate_apriltag_params(params: AprilTagGuidanceParams) -> None:
    for name in ("centring_gain_1_s", "max_speed_m_s", "centred_radius_m",
                 "descend_speed_m_s", "commit_distance_m", "lost_after_s"):
        if not getattr(params, name) > 0:
            raise ValueError(f"AprilTagGuidanceParams.{name} must be > 0, got "
                             f"{getattr(params, name)}")
    if params.descend_exit_factor < 1:
        raise ValueError("AprilTagGuidanceParams.descend_exit_factor must be >= 1")


@dataclasses.dataclass(frozen=True)
class TagDetection:
    """One frame's detector output: the tag centre in the camera frame, if seen."""

    visible: bool
    p_CT: np.ndarray  # (3,) m, tag centre in C (zeros when not visible)

    @staticmethod
    def from_vector(v) -> "TagDetection":
        """From the detector port's [visible, x, y, z]."""
        v = np.asarray(v, float)
        return TagDetection(bool(v[0] > 0.5), v[1:4].copy())


@dataclasses.dataclass(frozen=True)
class AprilTagState:
    """The law's memory. Frozen: a step returns a new one."""

    phase: str = "search"
    phase_start_s: float = 0.0
    last_seen_s: float = 0.0  # s, time of the last detection (the start before any)


@dataclasses.dataclass(frozen=True)
class AprilTagCommand:
    v_H: np.ndarray  # (3,) m/s, velocity setpoint in H
    yaw_rate_rad_s: float
    phase: str


def tag_position_H(p_CT, R_WB, p_BC) -> np.ndarray:
    """(3,) m, tag centre relative to the drone's CoM in H, from its position in C.

    p_BT = p_BC + R_BC p_CT; then R_HB = R_WH^T R_WB with R_WH the yaw rotation of B.
    """
    R_WB = np.asarray(R_WB, float)
    p_BT = np.asarray(p_BC, float) + R_BC @ np.asarray(p_CT, float)
    yaw = math.atan2(R_WB[1, 0], R_WB[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    R_HW = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return R_HW @ R_WB @ p_BT


def centring_velocity(offset_H_xy, params: AprilTagGuidanceParams) -> np.ndarray:
    """(2,) m/s: gain x offset, its magnitude clipped to max_speed_m_s."""
    v = params.centring_gain_1_s * np.asarray(offset_H_xy, float)
    speed = float(np.linalg.norm(v))
    if speed > params.max_speed_m_s:
        v *= params.max_speed_m_s / speed
    return v


def _enter(state: AprilTagState, phase: str, t: float) -> AprilTagState:
    if phase == state.phase:
        return state
    return dataclasses.replace(state, phase=phase, phase_start_s=t)


def _command(v_xy, vz, phase) -> AprilTagCommand:
    return AprilTagCommand(np.array([v_xy[0], v_xy[1], vz], float), 0.0, phase)


def apriltag_step(params: AprilTagGuidanceParams, state: AprilTagState,
                  detection: TagDetection, R_WB, p_BC, altitude_m: float,
                  t: float) -> tuple[AprilTagState, AprilTagCommand]:
    """One guidance update: (new state, command). Never changes its inputs.

    altitude_m: the altimeter's CoM height above the surface below (m).
    """
    zero = np.zeros(2)
    if state.phase == "lost":
        return state, _command(zero, 0.0, "lost")
    if state.phase in ("commit", "landed"):
        if altitude_m <= params.landed_altitude_m:
            state = _enter(state, "landed", t)
        return state, _command(zero, -params.descend_speed_m_s, state.phase)
    if not detection.visible:
        if t - state.last_seen_s >= params.lost_after_s:
            state = _enter(state, "lost", t)
            return state, _command(zero, 0.0, "lost")
        state = _enter(state, "search", t)
        return state, _command(zero, 0.0, "search")

    state = dataclasses.replace(state, last_seen_s=t)
    p_HT = tag_position_H(detection.p_CT, R_WB, p_BC)
    offset = p_HT[:2]
    radius = float(np.linalg.norm(offset))
    camera_distance = float(np.asarray(detection.p_CT, float)[2])
    v_xy = centring_velocity(offset, params)
    phase = state.phase
    if phase == "search":
        phase = "centre"
    if phase == "centre" and radius < params.centred_radius_m:
        phase = "descend"
    elif phase == "descend" and radius > params.descend_exit_factor * params.centred_radius_m:
        phase = "centre"
    if phase == "descend" and camera_distance < params.commit_distance_m:
        phase = "commit"
    state = _enter(state, phase, t)
    if phase == "commit":
        return state, _command(zero, -params.descend_speed_m_s, phase)
    vz = -params.descend_speed_m_s if phase == "descend" else 0.0
    return state, _command(v_xy, vz, phase)
