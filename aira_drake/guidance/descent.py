"""arpd, descend and landed: centre over the light with the array of downward PDs
(ArPD-N all along; AIRA with all three, the motorized PD at 90 deg), then descend.

``arpd`` holds the altitude and centres until the readings are equal; ``descend``
keeps centring gently, returns to ``arpd`` if the readings part again, and below
DescentParams.commit_altitude_m (or once a PD saturates) commits to the descent.
"""

import math

import numpy as np

from aira_drake.guidance.commands import command
from aira_drake.guidance.light_estimates import arpd_gradient_H, relative_spread
from aira_drake.guidance.recovery import lost_or_retry
from aira_drake.guidance.rigs import Rig
from aira_drake.guidance.roles import array_ready, backgrounds_v
from aira_drake.guidance.state import (DOWNWARD_TILT_RAD, condition_start_s, entered,
                                       held_for, replaced)


def arpd_velocity_H(rig: Rig, params, levels_v, altitude_m: float, floor_v: float,
                    indices=None, gain_scale: float = 1.0) -> np.ndarray:
    """(2,) m/s centring velocity in H from the array's levels.

    levels_v: (N,) V, each PD's reading above its zero (dark or background); floor_v:
    V, the mean level below which the array reads nothing (no velocity).
    grad ln E = -(m + 3) r / d^2 for downward PDs under an order-m Lambertian source,
    so the displacement to the light is about grad(V)/(V - dark) * h^2 / (m + 3)
    (h = altitude + source depth): the speed falls as the readings become equal, and
    the loop gain does not change with the height.
    """
    centring = params.centring
    idx = tuple(range(len(rig.mounts))) if indices is None else tuple(indices)
    v = np.asarray(levels_v, float)[list(idx)]
    level = float(v.mean())
    if level < floor_v:
        return np.zeros(2)
    g_rel = arpd_gradient_H(rig, levels_v, idx) / level
    h = max(altitude_m + params.source_depth_m, 0.0)
    velocity = gain_scale * centring.gain_1_s * g_rel * h * h / centring.log_gradient_factor
    speed = float(np.linalg.norm(velocity))
    if speed > centring.speed_max_m_s:
        velocity *= centring.speed_max_m_s / speed
    return velocity


def step_arpd(params, roles, reading, s, obs):
    t = obs.t
    if not array_ready(roles, obs.tilt, params.hold.tilt_tolerance_rad):
        return s, command(params, s, obs, tilt=DOWNWARD_TILT_RAD)
    if bool(np.any(obs.v[list(roles.array)] >= reading.saturation_v)):
        return _climb_out_of_saturation(params, s, obs)
    above = s.filtered_v - backgrounds_v(roles, s, obs)  # (N,) V above each PD's zero
    f = above[list(roles.array)]
    level = float(f.mean())
    floor = params.noise_floor_v(reading)
    s = replaced(
        s, tilt_cmd_rad=DOWNWARD_TILT_RAD,
        dim_since_s=condition_start_s(s.dim_since_s, level < floor, t),
        equal_since_s=condition_start_s(
            s.equal_since_s, relative_spread(f, 0.0) <= params.centring.equal_tolerance, t))
    if held_for(s.dim_since_s, t, params.recovery.lost_after_s):
        s = (entered(s, "yaw_sweep", t, tilt_cmd_rad=params.yaw_search.sweep_tilt_rad)
             if roles.law == "aira" else lost_or_retry(params, roles, s, t))
        return s, command(params, s, obs)
    if held_for(s.equal_since_s, t, params.centring.equal_hold_s):
        s = entered(s, "descend", t)
        return s, command(params, s, obs, vz=-params.descent.speed_m_s)
    v_xy = arpd_velocity_H(roles.rig, params, above, obs.est.altitude_m, floor, roles.array)
    s, v_xy = _with_centring_integral(params, s, v_xy, obs)
    return s, command(params, s, obs, v_xy=v_xy)


def _climb_out_of_saturation(params, s, obs):
    """Too low to centre: a saturated PD reads its clip level, so the array's readings
    look equal and would start the descent wherever the drone is (it reached 0.44 m
    over the bulb this way, 3-4 cm off, and came down on the glass's edge). Climb at
    the descent's speed, holding the integral's drift correction, up to
    CentringParams.saturated_climb_max_m; the held altitude is where the climb would
    stop under the altitude hold (speed / gain above the drone), so that once the
    readings come back the drone centres there instead of sinking back into
    saturation."""
    climb = params.descent.speed_m_s
    top = params.centring.saturated_climb_max_m
    ref = min(obs.est.altitude_m + climb / params.hold.altitude_gain_1_s, top)
    s = replaced(s, tilt_cmd_rad=DOWNWARD_TILT_RAD, equal_since_s=math.nan,
                 altitude_ref_m=max(ref, s.altitude_ref_m), centring_p_prev_m_s=np.zeros(0))
    vz = climb if obs.est.altitude_m < top else None  # None: hold the altitude
    return s, command(params, s, obs, v_xy=s.centring_integral_m_s, vz=vz)


def _with_centring_integral(params, s, v_p, obs, integrate: bool = True,
                            gain_scale: float = 1.0):
    """(state, v_p + the integral of the centring command, clamped). integrate=False
    holds it (committed descent: saturating PDs make the gradient meaningless);
    gain_scale: the one v_p was computed with (arpd_velocity_H).

    It integrates while the drone holds still over the light although its velocity
    loop has caught up with the last command: the signature of a drifting velocity
    estimate, which the integral is there to absorb. v_p is the gain times the
    displacement the array reads, so its change over the step, divided by the gain,
    is the drone's speed relative to the light whatever the estimate says (not while
    v_p is clipped at the speed cap, which hides it); the estimate's own velocity
    against the last command says whether the loop has settled (not when an approach
    starts from rest, or while it brakes). Both within
    CentringParams.integral_still_below_m_s."""
    centring = params.centring
    v_p = np.asarray(v_p, float)
    i = s.centring_integral_m_s
    prev = s.centring_p_prev_m_s
    if (integrate and prev.size
            and float(np.linalg.norm(v_p)) < (1.0 - 1e-6) * centring.speed_max_m_s):
        still = centring.integral_still_below_m_s
        gain = gain_scale * centring.gain_1_s
        light_speed = float(np.linalg.norm(v_p - prev)) / (obs.dt * gain)
        settled = float(np.linalg.norm(obs.est.v_H[:2] - (prev + i))) < still
        if light_speed < still and settled:
            i = i + centring.integral_rate_1_s * v_p * obs.dt
    n = float(np.linalg.norm(i))
    if n > centring.integral_max_m_s:
        i = i * (centring.integral_max_m_s / n)
    return replaced(s, centring_integral_m_s=i, centring_p_prev_m_s=v_p), v_p + i


def step_descend(params, roles, reading, s, obs):
    descent = params.descent
    t = obs.t
    if obs.est.altitude_m <= descent.landed_altitude_m:
        s = entered(s, "landed", t)
        return s, command(params, s, obs, vz=-descent.speed_m_s)
    v_xy = np.zeros(2)
    if roles.array and array_ready(roles, obs.tilt, params.hold.tilt_tolerance_rad):
        above = s.filtered_v - backgrounds_v(roles, s, obs)
        f = above[list(roles.array)]
        committed = (obs.est.altitude_m <= descent.commit_altitude_m
                     or bool(np.any(obs.v[list(roles.array)] >= reading.saturation_v)))
        spread = relative_spread(f, 0.0)
        if not committed and spread > descent.exit_factor * params.centring.equal_tolerance:
            s = entered(s, "arpd", t, altitude_ref_m=obs.est.altitude_m)
            return s, command(params, s, obs)
        v_xy = arpd_velocity_H(roles.rig, params, above, obs.est.altitude_m,
                               params.noise_floor_v(reading), roles.array,
                               gain_scale=descent.centring_fraction)
        s, v_xy = _with_centring_integral(params, s, v_xy, obs, integrate=not committed,
                                          gain_scale=descent.centring_fraction)
    return s, command(params, s, obs, v_xy=v_xy, vz=-descent.speed_m_s)


def step_landed(params, roles, reading, s, obs):
    # Horizontally, the centring integral alone: it is the drift of the velocity
    # estimate that the centring had absorbed, so the drone keeps holding still over
    # the pad. Zero would be a step of the setpoint by that drift at the touchdown, a
    # tilt just as the feet meet the glass, which tips a palm drone over.
    return s, command(params, s, obs, v_xy=s.centring_integral_m_s,
                      vz=-params.descent.speed_m_s, yaw_rate=0.0)
