"""Recovery: a search that found nothing (retry, then lost) and a sensor that looks
broken (hold, then retry or abort).

Retries follow ArduPilot's precision-landing state machine (AC_PrecLand_StateMachine:
when the target is lost, retry a bounded number of times, then a failsafe that stops
and hovers) with PX4's count (PLD_MAX_SRCH = 3 search attempts): each time the law
would end ``lost``, or a ``hold`` clears, it starts the search over (ArPD-N: waits
another ``lost_after_s`` in ``arpd``) while retries are left; retries are counted over
the whole episode, not reset by finding the light.
"""

import math

import numpy as np

from aira_drake.guidance import fault_detection
from aira_drake.guidance.commands import command
from aira_drake.guidance.roles import array_ready, backgrounds_v
from aira_drake.guidance.state import condition_start_s, entered, held_for, replaced


def search_again(params, roles, s, t):
    """The first phase of a new search, one retry used."""
    first = "arpd" if roles.law == "arpd" else "yaw_sweep"
    return entered(s, first, t, tilt_cmd_rad=params.yaw_search.sweep_tilt_rad,
                   retries=s.retries + 1, retry_times=s.retry_times + (t,))


def lost_or_retry(params, roles, s, t):
    """A search found nothing: search again while retries are left, else lost."""
    if s.retries >= params.recovery.search_retries:
        return entered(s, "lost", t)
    return search_again(params, roles, s, t)


def sensor_fault(params, roles, reading, s, obs):
    """(state with the detectors' memory updated, reason) where reason names the sensor
    that looks broken, "" when all look healthy."""
    t = obs.t
    word_v, since, reference = fault_detection.track_words(
        s.word_v, s.word_since_s, s.word_reference_v, obs.v, t, reading.lsb_v)
    lagging = roles.motorized and fault_detection.servo_lagging(
        s.last_tilt_cmd_rad, obs.tilt, params.hold.tilt_tolerance_rad)
    recovery = params.recovery
    detected = fault_detection.stuck_photodiodes(
        since, reference, t, obs.v, recovery.stuck_window_s - 1.5 * obs.dt, reading,
        recovery.stuck_noise_sigmas, recovery.stuck_change_factor)
    # Judged stuck, a PD stays so until its own reading changes (its word's time is t).
    previous = s.stuck_pd if s.stuck_pd.shape == detected.shape else detected
    stuck = detected | (previous & (since < t))
    s = replaced(s, word_v=word_v, word_since_s=since, word_reference_v=reference,
                 stuck_pd=stuck,
                 servo_lag_since_s=condition_start_s(s.servo_lag_since_s, lagging, t))
    if stuck.any():
        return s, f"stuck reading on photodiode {int(np.flatnonzero(stuck)[0])}"
    if roles.array and array_ready(roles, obs.tilt, params.hold.tilt_tolerance_rad):
        # Each PD's own zero: in daylight the motorized PD aimed down reads the ground,
        # not the sky-and-ground its horizontal sweep's background_v was (2.0 V against
        # 0.68 V outdoors), and would look dark beside the downward PDs.
        levels = (s.filtered_v - backgrounds_v(roles, s, obs))[list(roles.array)]
        if fault_detection.inconsistent_array(levels, params.noise_floor_v(reading),
                                              params.recovery.inconsistency_ratio):
            dark = roles.array[int(np.argmin(levels))]
            return s, f"inconsistent array: photodiode {dark} dark"
    if held_for(s.servo_lag_since_s, t, params.recovery.servo_fault_s):
        return s, "servo not following its command"
    return s, ""


def start_hold(params, s, obs, reason: str):
    """A sensor looks broken: hover, the servo where it was last commanded."""
    if not math.isfinite(s.last_tilt_cmd_rad):
        s = replaced(s, last_tilt_cmd_rad=obs.tilt)
    s = entered(s, "hold", obs.t, holds=s.holds + ((obs.t, reason),))
    return s, command(params, s, obs, yaw_rate=0.0, tilt=s.last_tilt_cmd_rad)


def step_hold(params, roles, s, obs, reason: str):
    """Hold until the sensor looks healthy (then search again, if a retry is left) or
    the timeout (then abort)."""
    t = obs.t
    if reason and t - s.phase_t0_s >= params.recovery.sensor_fault_timeout_s:
        s = entered(s, "aborted", t, abort_reason=reason)
    elif not reason:
        s = (search_again(params, roles, s, t) if s.retries < params.recovery.search_retries
             else entered(s, "aborted", t, abort_reason=s.holds[-1][1] + ", no retry left"))
        return s, command(params, s, obs)
    return s, command(params, s, obs, yaw_rate=0.0, tilt=s.last_tilt_cmd_rad)


def step_lost(params, roles, reading, s, obs):
    return s, command(params, s, obs, yaw_rate=0.0)


def step_aborted(params, roles, reading, s, obs):
    return s, command(params, s, obs, yaw_rate=0.0, tilt=s.last_tilt_cmd_rad
                      if math.isfinite(s.last_tilt_cmd_rad) else None)
