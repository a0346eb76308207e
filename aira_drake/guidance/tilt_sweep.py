"""tilt_sweep: the motorized PD swept from side-facing to downward, then held at the
tilt of the maximum (light_estimates.fit_tilt_sweep).

Substages: 0 servo to the start, 1 ramp up logging, 2 holding the maximum; in daylight
(GuidanceState.ambient_mode) also 3 turn away from the light, 4 ramp down facing away
(the ambient tilt profile and its fit v = a + b (n . up)), 5 turn back; the profile then
read is the difference toward - away.
"""

import math

import numpy as np

from aira_drake.frames import wrap_angle
from aira_drake.guidance.advance import edge_sidestep
from aira_drake.guidance.commands import command
from aira_drake.guidance.light_estimates import fit_tilt_sweep
from aira_drake.guidance.recovery import lost_or_retry
from aira_drake.guidance.state import DOWNWARD_TILT_RAD, at_light_time, entered, replaced
from aira_drake.guidance.yaw_search import height_above_light_m, single_pd_leg


def step_tilt_sweep(params, roles, reading, s, obs):
    tolerance = params.hold.tilt_tolerance_rad
    rate = params.tilt_sweep.sweep_rate_rad_s
    if s.substage == 0:  # servo to the start of the sweep
        if obs.tilt > tolerance:
            return s, command(params, s, obs, tilt=0.0)
        s = replaced(s, substage=1, tilt_cmd_rad=0.0)
    if s.substage == 1:  # ramp up, logging
        s = replaced(
            s, sweep_x_rad=np.append(s.sweep_x_rad, at_light_time(
                obs.tilt, s.tilt_step_rad, obs, reading.latency_s)),
            sweep_v=np.append(s.sweep_v, obs.v[roles.single]),
            tilt_cmd_rad=min(s.tilt_cmd_rad + rate * obs.dt, DOWNWARD_TILT_RAD))
        if s.tilt_cmd_rad >= DOWNWARD_TILT_RAD and obs.tilt >= DOWNWARD_TILT_RAD - tolerance:
            if s.ambient_mode:  # turn away from the light and sweep back down
                s = replaced(s, substage=3, phase_t0_s=obs.t,
                             yaw_target_rad=wrap_angle(s.yaw_target_rad + math.pi),
                             away_tilt_rad=np.zeros(0), away_up=np.zeros(0),
                             away_v=np.zeros(0), ambient_ab_v=())
                return s, command(params, s, obs)
            return _hold_tilt_sweep_max(params, roles, reading, s, obs, s.sweep_v,
                                        background_v=s.background_v)
        return s, command(params, s, obs)
    if s.substage in (3, 5):  # turning away (3) or back (5) at a fixed tilt
        if not _turned(params, s, obs):
            return s, command(params, s, obs)
        if s.substage == 5:
            away = np.interp(s.sweep_x_rad, s.away_tilt_rad, s.away_v)
            return _hold_tilt_sweep_max(params, roles, reading, s, obs, s.sweep_v - away,
                                        background_v=0.0)
        s = replaced(s, substage=4)
    if s.substage == 4:  # ramp down facing away, logging the ambient tilt profile
        n_B = roles.frames.normals_B(obs.tilt)[roles.single]
        s = replaced(
            s, away_tilt_rad=np.append(at_light_time(obs.tilt, s.tilt_step_rad, obs,
                                                     reading.latency_s), s.away_tilt_rad),
            away_up=np.append(float(n_B @ obs.est.up_B), s.away_up),
            away_v=np.append(obs.v[roles.single], s.away_v),
            tilt_cmd_rad=max(s.tilt_cmd_rad - rate * obs.dt, 0.0))
        if s.tilt_cmd_rad <= 0.0 and obs.tilt <= tolerance:
            order = np.argsort(s.away_tilt_rad, kind="stable")
            A = np.column_stack([np.ones(s.away_up.size), s.away_up])
            (a, b), *_ = np.linalg.lstsq(A, s.away_v, rcond=None)
            s = replaced(s, substage=5, phase_t0_s=obs.t,
                         away_tilt_rad=s.away_tilt_rad[order],
                         away_v=s.away_v[order], ambient_ab_v=(float(a), float(b)),
                         yaw_target_rad=wrap_angle(s.yaw_target_rad - math.pi))
        return s, command(params, s, obs)
    if abs(obs.tilt - s.best_tilt_rad) <= tolerance:  # holding the max
        s = _after_tilt_sweep(params, roles, s, obs)
    return s, command(params, s, obs)


def _turned(params, s, obs) -> bool:
    """The heading reached yaw_target_rad (or the turn timed out)."""
    return (abs(wrap_angle(s.yaw_target_rad - obs.est.yaw_rad))
            <= params.hold.heading_tolerance_rad
            or obs.t - s.phase_t0_s >= params.hold.turn_timeout_s)


def _hold_tilt_sweep_max(params, roles, reading, s, obs, profile_v, background_v: float):
    """After the sweep: servo to the tilt of the profile's maximum, or search again."""
    best, peak = fit_tilt_sweep(s.sweep_x_rad, profile_v)
    if _tilt_sweep_found_nothing(params, reading, s, best, peak - background_v):
        s = lost_or_retry(params, roles, s, obs.t)
        return s, command(params, s, obs)
    s = replaced(s, substage=2, best_tilt_rad=best, tilt_cmd_rad=best)
    return s, command(params, s, obs)


def _tilt_sweep_found_nothing(params, reading, s, best: float, peak_above_v: float) -> bool:
    """No light near the best tilt; or, probing for light under the drone, light that
    is not under it (a light ahead would have shown in the yaw sweep)."""
    if peak_above_v < params.noise_floor_v(reading):
        return True
    return s.overhead_probe and best < params.tilt_sweep.overhead_min_tilt_rad


def _after_tilt_sweep(params, roles, s, obs):
    """AIRA: advance. MPD: a leg of the range the tilt implies (r = h / tan(tilt)),
    or descend when that range is below the stop radius."""
    h = height_above_light_m(params, obs)
    tan_best = math.tan(min(s.best_tilt_rad, DOWNWARD_TILT_RAD - 1e-6))
    s = replaced(s, range_est_m=h / max(tan_best, 1e-6))
    if roles.law == "aira":
        goal = s.heading_leg_m
        if not np.isnan(s.jump_xy_m[0]):  # among an opening's edges: shorter legs
            goal = min(goal, max(params.advance.after_jump_leg_fraction * s.range_est_m, h))
        side_m, side_xy = edge_sidestep(params, s, obs.est.yaw_rad + roles.single_az_rad)
        return entered(s, "advance", obs.t, leg_goal_m=goal,
                       sidestep_left_m=side_m, sidestep_xy=side_xy)
    return single_pd_leg(params, s, obs)
