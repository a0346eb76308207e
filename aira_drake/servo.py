"""Tilt servo of the motorized photodiode: parameters and one exact update step."""

import dataclasses
import math


@dataclasses.dataclass
class ServoParams:
    """A hobby micro servo (SG90 class) tilting the photodiode."""

    # SG90 datasheet: 0.1 s / 60 deg at 4.8 V, i.e. about 10.5 rad/s at no load.
    max_rate_rad_s: float = 10.5
    # Position loop of a hobby servo settles in a few tens of ms for small steps.
    time_constant_s: float = 0.03
    min_tilt_deg: float = 0.0  # side-facing (paper: 0 deg)
    max_tilt_deg: float = 90.0  # downward-facing (paper: 90 deg)
    # Hz. A hobby servo takes a new position command once per 20 ms PWM frame (50 Hz).
    update_rate_hz: float = 50.0


def servo_step(tilt_rad: float, command_rad: float, dt: float, params: ServoParams) -> float:
    """One exact first-order step towards the (limited) command, then the rate limit."""
    lo, hi = math.radians(params.min_tilt_deg), math.radians(params.max_tilt_deg)
    target = min(max(command_rad, lo), hi)
    alpha = 1.0 - math.exp(-dt / params.time_constant_s)
    step = alpha * (target - tilt_rad)
    max_step = params.max_rate_rad_s * dt
    step = min(max(step, -max_step), max_step)
    return min(max(tilt_rad + step, lo), hi)
