"""advance: fly towards the light at constant altitude on the single PD, raising its
tilt with the growth of the intensity (light_estimates.tilt_rate_rad_s).

The advance ends, for a new yaw sweep, when the intensity stops growing (overshoot,
heading error), when the light dims to nothing, after the leg's length (SPD, MPD; AIRA
on an uncertain heading) or AdvanceParams.max_duration_s, and on a line-of-sight jump
of any PD (aira_drake.guidance.trend_break). AIRA leaves for ``arpd`` when the downward
PDs catch up with a motorized one aimed steeply down. After a jump, an advance first
steps sideways off the line on which the shadow's edge lies (edge_sidestep).
"""

import math

import numpy as np

from aira_drake.guidance.commands import clip, command
from aira_drake.guidance.light_estimates import (best_tilt_from_ratio, tilt_rate_rad_s,
                                                 window_slope)
from aira_drake.guidance.roles import backgrounds_v, single_and_down_levels
from aira_drake.frames import heading_velocity, world_from_heading_xy
from aira_drake.guidance.state import (DOWNWARD_TILT_RAD, condition_start_s, entered,
                                       held_for, replaced)
from aira_drake.guidance.trend_break import TrendBreakState, trend_break_step


def step_advance(params, roles, reading, s, obs):
    advance = params.advance
    t, dt = obs.t, obs.dt
    if s.sidestep_left_m > 0.0:
        return _step_sideways(params, s, obs)
    keep = s.window_t > t - advance.slope_window_s
    window_t = np.append(s.window_t[keep], t)
    background = backgrounds_v(roles, s, obs)
    window_v = np.append(s.window_v[keep], obs.v[roles.single] - background[roles.single])
    slope, mean = window_slope(window_t, window_v)
    floor = params.noise_floor_v(reading)
    tilt_cmd = s.tilt_cmd_rad
    if roles.motorized:
        rate = _tilt_tracking_rate(params, roles, reading, s, obs,
                                   slope / mean if mean >= floor else 0.0, background)
        tilt_cmd = clip(tilt_cmd + rate * dt, 0.0, DOWNWARD_TILT_RAD)
    full = t - s.phase_t0_s >= advance.slope_window_s
    peak = max(s.peak_level_v, mean) if full else s.peak_level_v
    # A drop of the window mean counts when it is stall_drop_fraction of the peak and
    # more than the mean's noise (stall_sigma standard errors, each reading's error
    # reading_noise_v with the rounding of a level moving across codes) plus one LSB:
    # with the noise below one LSB a mean of quantised readings does not resolve less
    # than a step (a steady level a hair below a code boundary reads one code lower).
    drop = max(advance.stall_drop_fraction * peak,
               reading.lsb_v
               + advance.stall_sigma * reading.reading_noise_v / math.sqrt(window_v.size))
    s = replaced(
        s, window_t=window_t, window_v=window_v, tilt_cmd_rad=tilt_cmd, peak_level_v=peak,
        leg_travel_m=s.leg_travel_m + float(np.linalg.norm(obs.est.v_H[:2])) * dt,
        stall_since_s=condition_start_s(s.stall_since_s, full and mean < peak - drop, t),
        switch_since_s=condition_start_s(
            s.switch_since_s, _switch_to_array(params, roles, reading, s, background), t),
        dim_since_s=condition_start_s(s.dim_since_s, full and mean < floor, t))
    if advance.detect_los_jump and roles.law in ("aira", "mpd"):
        s, jumped = _watch_for_los_jump(params, roles, reading, s, obs)
        if jumped:
            nxt = entered(s, "yaw_sweep", t, tilt_cmd_rad=params.yaw_search.sweep_tilt_rad)
            return nxt, command(params, nxt, obs)
    nxt = _advance_transition(params, roles, s, obs)
    if nxt is not None:
        return nxt, command(params, nxt, obs)
    speed = advance.cruise_speed_m_s
    if math.isfinite(s.leg_goal_m):
        speed = _slowing_speed(params, speed, s.leg_goal_m - s.leg_travel_m)
    c, sn = math.cos(roles.single_az_rad), math.sin(roles.single_az_rad)
    vz = _glide_vz(params, roles, reading, s, obs, speed, background) if roles.glide else None
    if vz is not None:  # what later phases hold is where the glide has got to
        s = replaced(s, altitude_ref_m=max(obs.est.altitude_m, advance.glide_floor_m))
    return s, command(params, s, obs, v_xy=(speed * c, speed * sn), vz=vz)


def _glide_vz(params, roles, reading, s, obs, speed_m_s: float, background_v):
    """m/s, aira3d's vertical speed along the approach (<= 0), or None to hold the
    altitude: the bulb not in sight below, the motorized PD aimed too shallow for its
    tilt to give the slope, or the glide floor reached (AdvanceParams.glide_*)."""
    advance = params.advance
    above_floor = obs.est.altitude_m - advance.glide_floor_m
    if above_floor <= 0.0 or obs.tilt < advance.glide_min_tilt_rad:
        return None
    _, down = single_and_down_levels(roles, s, background_v)
    if down < params.noise_floor_v(reading):
        return None
    sink = advance.glide_fraction * speed_m_s * math.tan(obs.tilt)
    # Never faster than the final descent; near the floor, the altitude hold's own
    # approach, so it levels off there without overshoot.
    return -min(sink, params.descent.speed_m_s, params.hold.altitude_gain_1_s * above_floor)


def _watch_for_los_jump(params, roles, reading, s, obs):
    """The paper's line-of-sight jump, on the single PD or on any downward PD (near an
    opening the bulb may first come into view below the drone). Each PD has its own
    detector: PDs a few cm apart cross a shadow's edge samples apart, so their mean
    shows a staircase rather than a step.

    The paper's answer is to stop and sweep again. A jump also means the drone has
    just crossed a shadow's boundary: the edge that cast it lies on the straight line
    from here to the light. (state, jumped): the state remembers where, and the
    direction of motion, for the sidestep before the next advance (edge_sidestep).
    """
    trend, jump = trend_break_step(s.trend, obs.t, float(obs.v[roles.single]), reading)
    down = roles.down if params.advance.detect_los_jump_below else ()
    trend_down = s.trend_down or tuple(TrendBreakState() for _ in down)
    stepped = [trend_break_step(state, obs.t, float(obs.v[i]), reading)
               for state, i in zip(trend_down, down)]
    s = replaced(s, trend=trend, trend_down=tuple(state for state, _ in stepped))
    jump_down = any(hit is not None for _, hit in stepped)
    if jump is None and not jump_down:
        return s, False
    motion = world_from_heading_xy(obs.est.v_H[:2], obs.est.yaw_rad)
    speed = float(np.linalg.norm(motion))
    return replaced(s, los_jumps=s.los_jumps + (obs.t,), jump_xy_m=s.position_xy_m.copy(),
                    jump_motion_xy=motion / speed if speed > 0.0 else np.zeros(2)), True


def edge_sidestep(params, s, heading_yaw_rad: float):
    """(m, (2,) unit in W): the sideways step to take before an advance along
    heading_yaw_rad (the single PD's azimuth in W), and its direction.

    After a jump at J the edge lies on the line through J towards the light, which
    the advance's heading u now points at. The drone crossed that line moving along m
    into the light, so the lit side is m's component across u, n; the drone is
    o = (p - J) . n from the line and steps along n by edge_clearance_m - o when that
    is positive. Nothing to do without a jump, or when the drone crossed the line
    nearly head-on (|m x u| < 0.25: it then flies along the line away from where it
    crossed, and n is undefined).
    """
    if np.isnan(s.jump_xy_m[0]):
        return 0.0, np.zeros(2)
    u = np.array([math.cos(heading_yaw_rad), math.sin(heading_yaw_rad)])
    across = s.jump_motion_xy - float(s.jump_motion_xy @ u) * u
    norm = float(np.linalg.norm(across))
    if norm < 0.25:
        return 0.0, np.zeros(2)
    n = across / norm
    offset = float((s.position_xy_m - s.jump_xy_m) @ n)
    return max(params.advance.edge_clearance_m - offset, 0.0), n


def _step_sideways(params, s, obs):
    """Fly along s.sidestep_xy until s.sidestep_left_m is flown, heading and tilt held;
    then the advance starts afresh (its windows and timers from here)."""
    moved = float(world_from_heading_xy(obs.est.v_H[:2], obs.est.yaw_rad)
                  @ s.sidestep_xy) * obs.dt
    left = s.sidestep_left_m - max(moved, 0.0)
    if left <= 0.0:
        s = entered(s, "advance", obs.t, leg_goal_m=s.leg_goal_m, sidestep_left_m=0.0)
        return s, command(params, s, obs)
    s = replaced(s, sidestep_left_m=left)
    speed = _slowing_speed(params, params.advance.sidestep_speed_m_s, left)
    v_H = heading_velocity(np.append(speed * s.sidestep_xy, 0.0), obs.est.yaw_rad)
    return s, command(params, s, obs, v_xy=v_H[:2])


def _slowing_speed(params, cap_m_s: float, left_m: float) -> float:
    """m/s, a leg's speed: the cap, slowing in proportion to the distance left
    (SinglePdParams.approach_gain_1_s) down to 5 cm/s so it ends without overshoot."""
    return min(cap_m_s, max(params.single_pd.approach_gain_1_s * left_m, 0.05))


def _switch_to_array(params, roles, reading, s, background_v) -> bool:
    """AIRA: the downward PDs read at least switch_ratio times the motorized one."""
    if roles.law != "aira":
        return False
    single, down = single_and_down_levels(roles, s, background_v)
    return (down >= params.noise_floor_v(reading)
            and down >= params.advance.switch_ratio * single)


def _tilt_tracking_rate(params, roles, reading, s, obs, dlnE_dt: float,
                        background_v) -> float:
    """rad/s: the paper's feed-forward, tilt raised with the growth of the intensity,
    plus (AIRA) a pull towards the best tilt seen by the downward PDs.

    The feed-forward alone keeps sin(tilt) / sin(best tilt) constant (it integrates to
    sin(tilt) ~ E^(1/n)), so an error of the tilt sweep, large when the light is far and
    faint, never decays; the downward PDs rise above the noise within a few metres and
    then fix it.
    """
    advance = params.advance
    rate = tilt_rate_rad_s(max(s.tilt_cmd_rad, advance.min_track_tilt_rad), dlnE_dt,
                           advance.irradiance_distance_exponent)
    if roles.down:
        single, down = single_and_down_levels(roles, s, background_v)
        floor = params.noise_floor_v(reading)
        if down >= floor and single >= floor:
            best = best_tilt_from_ratio(down / single, obs.tilt)
            weight = down**2 / (down**2 + advance.ratio_half_weight_v**2)
            rate += weight * advance.tilt_correction_gain_1_s * (best - obs.tilt)
    limit = params.tilt_sweep.sweep_rate_rad_s
    return clip(rate, -limit, limit)


def _advance_transition(params, roles, s, obs):
    """The next phase when the advance ends, else None."""
    advance = params.advance
    t = obs.t
    if held_for(s.switch_since_s, t, advance.switch_hold_s):
        if s.tilt_cmd_rad >= advance.switch_min_tilt_rad:
            return entered(s, "arpd", t, yaw_target_rad=obs.est.yaw_rad,
                           tilt_cmd_rad=DOWNWARD_TILT_RAD)
        # The downward PDs caught up with a motorized PD aimed near the horizon: they
        # see light it is not aimed at (the bulb come into view below the drone beside
        # an opening), not a light within the array's reach. Measure again.
        return entered(s, "yaw_sweep", t, tilt_cmd_rad=params.yaw_search.sweep_tilt_rad)
    if (held_for(s.stall_since_s, t, advance.stall_time_s)
            or s.leg_travel_m >= s.leg_goal_m
            or t - s.phase_t0_s >= advance.max_duration_s
            or held_for(s.dim_since_s, t, params.recovery.lost_after_s)):
        return entered(s, "yaw_sweep", t, tilt_cmd_rad=params.yaw_search.sweep_tilt_rad)
    return None
