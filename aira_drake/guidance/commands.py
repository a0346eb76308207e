"""The photodiode law's output, and what it commands when a phase says nothing else:
hover, hold the altitude, the heading and the servo tilt."""

import dataclasses
import math

import numpy as np

from aira_drake.frames import wrap_angle
from aira_drake.guidance.params import GuidanceParams


@dataclasses.dataclass
class Command:
    """Setpoints for the flight controller and the servo."""

    v_H: np.ndarray  # (3,) m/s, velocity setpoint in H
    yaw_rate_rad_s: float  # rad/s
    tilt_rad: float  # rad, servo command (0 side-facing .. pi/2 downward)
    phase: str  # one of aira_drake.guidance.state.PHASES


def clip(x: float, lo: float, hi: float) -> float:
    """np.clip for one float (np.clip costs ~10 us a call; this runs at 25 Hz)."""
    return min(max(float(x), lo), hi)


def heading_hold_rate(params: GuidanceParams, target: float, yaw: float) -> float:
    """rad/s, towards the target heading (0 without one), clipped."""
    if math.isnan(target):  # no heading to hold
        return 0.0
    return clip(params.hold.yaw_gain_1_s * wrap_angle(target - yaw),
                -params.hold.yaw_rate_max_rad_s, params.hold.yaw_rate_max_rad_s)


def command(params: GuidanceParams, state, obs, v_xy=(0.0, 0.0), vz=None, yaw_rate=None,
            tilt=None) -> Command:
    """A Command; defaults: hover, hold the altitude, the heading and the tilt."""
    if vz is None:
        vz = clip(params.hold.altitude_gain_1_s * (state.altitude_ref_m - obs.est.altitude_m),
                  -params.hold.vertical_speed_max_m_s, params.hold.vertical_speed_max_m_s)
    if yaw_rate is None:
        yaw_rate = heading_hold_rate(params, state.yaw_target_rad, obs.est.yaw_rad)
    return Command(v_H=np.array([v_xy[0], v_xy[1], vz], float), yaw_rate_rad_s=float(yaw_rate),
                   tilt_rad=float(state.tilt_cmd_rad if tilt is None else tilt),
                   phase=state.phase)
