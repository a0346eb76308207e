"""yaw_sweep and face_max: find the light's azimuth, turn to it, and (SPD) start a leg.

The yaw sweep is a virtual ArPD ("the drone can create a virtual array by turning"):
the first harmonic of the reading against the PD's azimuth points to the light for any
lobe symmetric about it (light_estimates.fit_yaw_sweep). The sweep keeps turning while
the fitted direction is uncertain (a faint light), and its heading error bounds the
next advance's length.
"""

import math

import numpy as np

from aira_drake.frames import wrap_angle
from aira_drake.guidance.commands import command
from aira_drake.guidance.light_estimates import (fit_yaw_lobe, fit_yaw_sweep,
                                                 sweep_background_v,
                                                 sweep_direction_error_rad)
from aira_drake.guidance.recovery import lost_or_retry
from aira_drake.guidance.state import at_light_time, entered, replaced


def height_above_light_m(params, obs) -> float:
    """m, the drone above the light (the altimeter's height plus the source depth)."""
    return max(obs.est.altitude_m + params.source_depth_m, 1e-3)


def step_yaw_sweep(params, roles, reading, s, obs):
    search = params.yaw_search
    if s.substage == 0:
        if roles.motorized and (abs(obs.tilt - search.sweep_tilt_rad)
                                > params.hold.tilt_tolerance_rad):
            return s, command(params, s, obs, yaw_rate=0.0, tilt=search.sweep_tilt_rad)
        s = replaced(s, substage=1, sweep_start_rad=s.yaw_unwrapped_rad)
    yaw = at_light_time(s.yaw_unwrapped_rad, s.yaw_step_rad, obs, reading.latency_s)
    up = float(roles.frames.normals_B(obs.tilt)[roles.single] @ obs.est.up_B)
    s = replaced(
        s, sweep_x_rad=np.append(s.sweep_x_rad, yaw + roles.single_az_rad),
        sweep_v=np.append(s.sweep_v, obs.v[roles.single]),
        sweep_up=np.append(s.sweep_up, up))
    turns = int(abs(s.yaw_unwrapped_rad - s.sweep_start_rad) // (2.0 * math.pi))
    if turns > s.sweep_turns:
        s = replaced(s, sweep_turns=turns)
        if turns >= search.max_turns or _sweep_direction_error_rad(
                params, reading, _daylight_corrected(params, roles, reading, s)) \
                <= search.direction_tolerance_rad:
            s = _after_yaw_sweep(params, roles, reading, s, obs)
            return s, command(params, s, obs, yaw_rate=0.0)
    return s, command(params, s, obs, yaw_rate=search.sweep_rate_rad_s,
                      tilt=search.sweep_tilt_rad)


def _sweep_direction_error_rad(params, reading, s) -> float:
    """rad, the sweep's direction error for one reading's error reading_noise_v: the
    noise at the ADC's data rate and the rounding (LSB / sqrt(12)) in quadrature. A sweep
    moves the level across codes, so the rounding varies from sample to sample like
    noise; with the noise below one LSB it is the larger term (51 uV against 37 uV at
    250 SPS), and at the detection floor (contrast 3 LSB) one 100-sample turn gives
    2.2 deg."""
    fit = fit_yaw_sweep(s.sweep_x_rad, s.sweep_v, params.yaw_search.sweep_bins)
    return sweep_direction_error_rad(fit, s.sweep_v.size, reading.reading_noise_v)


def _side_facing(params, roles) -> bool:
    """The yaw sweep turns a motorized PD held horizontal."""
    return roles.motorized and params.yaw_search.sweep_tilt_rad <= params.hold.tilt_tolerance_rad


def _ambient_dominated(search, reading, background_v: float, fit) -> bool:
    """Daylight dominates: the sweep's level away from the light stands
    ambient_contrast_ratio times its contrast above dark."""
    return (background_v - reading.dark_v
            > search.ambient_contrast_ratio * 2.0 * fit.amplitude_v)


def _daylight_corrected(params, roles, reading, s):
    """s with the yaw sweep's readings corrected for the drone's own attitude in
    daylight (attitude_corrected_v); s itself indoors, where the sweep reads the
    light as it is, and on a rig without downward PDs to measure the ground by."""
    search = params.yaw_search
    if not (roles.down and s.sweep_v.size and _side_facing(params, roles)):
        return s
    fit = fit_yaw_sweep(s.sweep_x_rad, s.sweep_v, search.sweep_bins)
    side_v = sweep_background_v(s.sweep_x_rad, s.sweep_v, search.sweep_bins)
    if not _ambient_dominated(search, reading, side_v, fit):
        return s
    # The downward PDs' level does not change as the drone turns: their filtered one.
    b = side_v - float(np.mean(s.filtered_v[list(roles.down)]))
    return replaced(s, sweep_v=attitude_corrected_v(s.sweep_v, s.sweep_up, b))


def attitude_corrected_v(readings_v, up, daylight_slope_v) -> np.ndarray:
    """(M,) V, a yaw sweep's readings as if the PD had stayed horizontal (n . up = 0).

    In daylight a PD with normal n reads a + b (n . up) (roles.backgrounds_v): the
    isotropic sky above and the Lambertian ground below, (E_sky (1 + n . up) + E_ground
    (1 - n . up)) / 2, b of order volts against the bulb's tens of mV. The drone's
    attitude moves n . up while it turns: a yaw rate started or stopped on mismatched
    motors pitches a palm drone by 3-6 deg (n . up up to 0.1), which read 80 mV, four
    times the bulb's lobe 3 m away, and made a false lobe that the heading followed
    110 deg off the bulb (scenes/outdoor.yaml, seed 1). The slope b is what the
    drone's own PDs read: the side PD level, a, less the downward PDs (n . up = -1,
    the ground: a - b); the attitude is the estimate's (an IMU's roll and pitch). A
    least-squares fit of b beside the lobe's harmonics was tried and is
    ill-conditioned over one turn (b from -5 to 1.8 V/unit against the 1.3 of the
    sensors)."""
    return np.asarray(readings_v, float) - daylight_slope_v * np.asarray(up, float)


def _sweep_heading(params, reading, s, fit) -> tuple[float, float]:
    """(rad, its standard error rad): the light's azimuth from the lobe around the
    sweep's peak where the whole turn is measurably pulled off it, else from the whole
    turn.

    The whole turn is the less noisy of the two; the lobe is blind to light from
    behind. So the lobe is taken when the two differ by more than the lobe's own noise
    (the difference is then the whole turn's bias, not chance) and that noise is
    within lobe_max_error_rad; near the detection floor, where they agree within the
    noise, the whole turn is."""
    search = params.yaw_search
    lobe = fit_yaw_lobe(s.sweep_x_rad, s.sweep_v, reading.reading_noise_v,
                        search.sweep_bins)
    pulled = abs(wrap_angle(fit.angle_rad - lobe.angle_rad)) > lobe.error_rad
    if pulled and lobe.error_rad <= search.lobe_max_error_rad:
        return lobe.angle_rad, lobe.error_rad
    return fit.angle_rad, sweep_direction_error_rad(fit, s.sweep_v.size,
                                                    reading.reading_noise_v)


def _heading_leg_m(params, direction_error_rad: float) -> float:
    """m, how far a heading this uncertain may be flown (assumed_side_clearance_m)."""
    clearance = params.yaw_search.assumed_side_clearance_m
    spread = 2.0 * direction_error_rad
    if spread >= 0.5 * math.pi:
        return clearance
    return clearance / max(math.tan(spread), 1e-9)


def _after_yaw_sweep(params, roles, reading, s, obs):
    """face_max when the sweep shows direction. Otherwise the light may be under the
    drone (a side-facing PD does not see it there): a motorized PD sweeps its tilt,
    which ends in lost if that shows nothing either; the 45 deg SPD descends if it
    reads light, else lost."""
    search = params.yaw_search
    s = _daylight_corrected(params, roles, reading, s)
    fit = fit_yaw_sweep(s.sweep_x_rad, s.sweep_v, search.sweep_bins)
    floor = params.noise_floor_v(reading)
    side_facing = _side_facing(params, roles)
    if side_facing:
        background = sweep_background_v(s.sweep_x_rad, s.sweep_v, search.sweep_bins)
        s = replaced(s, background_v=max(background, reading.dark_v))
    directional = 2.0 * fit.amplitude_v >= floor
    if side_facing:
        s = replaced(s, ambient_mode=_ambient_dominated(search, reading, s.background_v, fit),
                     ambient_ab_v=())
    if directional:
        direction_rad, error_rad = _sweep_heading(params, reading, s, fit)
        level = max(fit.offset_v - reading.dark_v, floor)
        s = replaced(s, heading_leg_m=_heading_leg_m(params, error_rad))
        return entered(s, "face_max", obs.t,
                       yaw_target_rad=wrap_angle(direction_rad - roles.single_az_rad),
                       range_est_m=fit.amplitude_v / level * height_above_light_m(params, obs))
    s = replaced(s, heading_leg_m=math.inf)
    if roles.motorized:  # maybe the light is under the drone: the tilt sweep decides
        return entered(s, "tilt_sweep", obs.t, yaw_target_rad=obs.est.yaw_rad,
                       overhead_probe=True)
    if fit.offset_v - reading.dark_v >= floor:  # SPD: bright, no direction: overhead
        return entered(s, "descend", obs.t)
    return lost_or_retry(params, roles, s, obs.t)


def step_face_max(params, roles, reading, s, obs):
    error = wrap_angle(s.yaw_target_rad - obs.est.yaw_rad)
    if (abs(error) <= params.hold.heading_tolerance_rad
            or obs.t - s.phase_t0_s >= params.hold.turn_timeout_s):
        s = _after_face_max(params, roles, s, obs)
        return s, command(params, s, obs)
    return s, command(params, s, obs, tilt=params.yaw_search.sweep_tilt_rad)


def _after_face_max(params, roles, s, obs):
    """Motorized: sweep the tilt. SPD: a leg towards the light, or descend when the
    sweep's relative contrast (= r/h for the 45 deg PD) says it is overhead."""
    if roles.motorized:
        return entered(s, "tilt_sweep", obs.t)
    return single_pd_leg(params, s, obs)


def single_pd_leg(params, s, obs):
    """SPD and MPD: an advance of a fraction of the range estimate, or the descent
    when the estimate says the light is below."""
    legs = params.single_pd
    if s.range_est_m < legs.stop_radius_m:
        return entered(s, "descend", obs.t)
    goal = min(legs.step_fraction * s.range_est_m, legs.max_step_m, s.heading_leg_m)
    return entered(s, "advance", obs.t, leg_goal_m=goal)
