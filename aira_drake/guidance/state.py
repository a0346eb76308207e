"""What the photodiode law reads, remembers and how it moves between phases.

GuidanceState is plain data, never mutated: every change makes a new state
(``replaced``), and entering a phase (``entered``) clears the memory that belongs to
the phase left. Observation is one step's inputs; Estimate what the drone knows of
itself. The phases themselves are described in aira_drake/guidance/photodiode_law.py.
"""

import dataclasses
import math

import numpy as np

from aira_drake.frames import world_from_heading_xy, wrap_angle
from aira_drake.guidance.params import GuidanceParams
from aira_drake.guidance.trend_break import TrendBreakState

PHASES: tuple[str, ...] = ("yaw_sweep", "face_max", "tilt_sweep", "advance", "arpd",
                           "descend", "landed", "lost", "hold", "aborted")
TERMINAL_PHASES: tuple[str, ...] = ("landed", "lost", "aborted")

# rad, servo tilt facing straight down; 0 faces sideways (aira_drake.guidance.rigs).
DOWNWARD_TILT_RAD = 0.5 * math.pi


@dataclasses.dataclass
class Estimate:
    """What the drone knows about itself (IMU, optical flow, altimeter)."""

    altitude_m: float  # m, CoM above the surface below it (altimeter)
    yaw_rad: float  # rad, heading of x_B about world z
    v_H: np.ndarray  # (3,) m/s, velocity in H
    # The world's up direction in B (IMU attitude): what a PD facing n_B sees of a sky
    # brighter than the ground goes with n_B . up_B
    # (YawSearchParams.ambient_contrast_ratio).
    up_B: np.ndarray = dataclasses.field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))


@dataclasses.dataclass(frozen=True)
class Observation:
    """One step's inputs."""

    v: np.ndarray  # (N,) V raw readings
    tilt: float  # rad, measured servo tilt
    est: Estimate
    t: float  # s
    dt: float  # s


@dataclasses.dataclass
class GuidanceState:
    """Everything the law remembers; plain data, deep-copyable, never mutated."""

    # --- Phase bookkeeping -----------------------------------------------------------
    phase: str
    phase_t0_s: float = math.nan  # s, when the phase was entered
    history: tuple = ()  # ((phase, t_enter_s), ...)
    substage: int = 0  # within a sweep: 0 servo moving to the start, 1 sweeping, 2 (tilt) to max
    # --- Every phase: the held altitude and heading, filters, servo ---------------
    altitude_ref_m: float = math.nan  # m, altitude held outside the descent
    # m in W, horizontal position integrated from the velocity estimate since the start
    # (it drifts with the estimate: a few cm over the seconds it is used for)
    position_xy_m: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    filtered_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V, EMA
    yaw_prev_rad: float = math.nan  # rad, last yaw estimate
    yaw_unwrapped_rad: float = math.nan  # rad, yaw without 2 pi jumps
    # rad, the yaw estimate's and measured servo tilt's change over the last step, and
    # the tilt then: a reading's light is older than the step that gets it
    # (ReadingConstants.latency_s), and the sweeps log it against the yaw and tilt of
    # its own time (at_light_time).
    yaw_step_rad: float = 0.0
    tilt_step_rad: float = 0.0
    tilt_prev_rad: float = math.nan
    yaw_target_rad: float = math.nan  # rad, heading to hold
    tilt_cmd_rad: float = 0.0  # rad, servo command
    last_tilt_cmd_rad: float = math.nan  # rad, the servo command of the previous step
    # V, reading without the light's direct path (dark + ambient + diffuse), the zero of
    # every level and ratio; from the back half of side-facing yaw sweeps, else dark_v.
    background_v: float = math.nan
    # --- Sweeps (yaw_search, tilt_sweep) ----------------------------------------------
    sweep_start_rad: float = math.nan  # rad, unwrapped yaw where the yaw sweep started
    sweep_x_rad: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # az / tilt
    sweep_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V, readings
    # the yaw sweep's single PD normal . up at each reading (its elevation, which
    # daylight reads: yaw_search.attitude_corrected_v)
    sweep_up: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    sweep_turns: int = 0  # full turns in this yaw sweep so far
    # m, longest advance the last yaw sweep's heading error allows (see
    # YawSearchParams.assumed_side_clearance_m); kept across face_max and tilt_sweep.
    heading_leg_m: float = math.inf
    # Ambient-dominated readings (YawSearchParams.ambient_contrast_ratio): the tilt
    # sweep facing away from the light logs (away_tilt_rad, away_up, away_v), the
    # motorized PD's normal . up and reading, and fits the daylight model
    # v = a + b (n . up) (ambient_ab_v: uniform sky over a uniform ground seen by a
    # cosine PD), the zero of every level from then on, whatever the PD's tilt and the
    # drone's attitude.
    ambient_mode: bool = False
    away_tilt_rad: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    away_up: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    away_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V
    ambient_ab_v: tuple = ()  # (a, b) V
    best_tilt_rad: float = math.nan  # rad, from the last tilt sweep
    # The tilt sweep checks for light under the drone after a yaw sweep without contrast.
    overhead_probe: bool = False
    range_est_m: float = math.nan  # m, single-PD range estimate
    # --- advance ------------------------------------------------------------------
    leg_goal_m: float = math.inf  # m, distance to fly in this advance leg
    leg_travel_m: float = 0.0  # m, flown in this leg
    window_t: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # s
    window_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V above dark
    peak_level_v: float = 0.0  # V, highest window mean in this leg
    trend: TrendBreakState = TrendBreakState()  # the jump detector, reset per phase
    trend_down: tuple = ()  # (TrendBreakState, ...): the same on each downward PD
    # Where the last line-of-sight jump was seen (dead-reckoned, m in W) and the unit
    # direction the drone was moving then: the shadow's edge lies on the line from
    # there to the light (advance.edge_sidestep).
    jump_xy_m: np.ndarray = dataclasses.field(default_factory=lambda: np.full(2, np.nan))
    jump_motion_xy: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    # m left to fly sideways, along sidestep_xy (unit, W), before the advance proper
    sidestep_left_m: float = 0.0
    sidestep_xy: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    los_jumps: tuple = ()  # s, times at which a line-of-sight jump stopped an advance
    # --- Timers (s, when a condition started to hold; nan when it does not) ---------
    stall_since_s: float = math.nan
    switch_since_s: float = math.nan
    equal_since_s: float = math.nan
    dim_since_s: float = math.nan
    # --- arpd and descend -------------------------------------------------------------
    # m/s in H, integral of the ArPD centring command (CentringParams.integral_*)
    centring_integral_m_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    # m/s in H, the last step's centring P command (empty before the first): its change
    # tells whether the drone holds still over the light (descent._with_centring_integral)
    centring_p_prev_m_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    # --- Recovery: searches started over (retries), and every hold as (t, reason) ---
    retries: int = 0
    retry_times: tuple = ()  # s
    holds: tuple = ()  # ((t_s, reason), ...)
    abort_reason: str = ""
    # The stuck-reading detector (fault_detection.track_words): each PD's reading when it
    # last changed by half an ADC step or more, and when; row i of word_reference_v holds
    # all PDs' readings at that time (the others' change while PD i stays unchanged).
    word_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V
    word_since_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # s
    word_reference_v: np.ndarray = dataclasses.field(  # (N, N) V
        default_factory=lambda: np.zeros((0, 0)))
    # (N,) bool, PDs judged stuck: they stay so until their reading changes again (the
    # evidence, the others' change, ends when the drone holds still).
    stuck_pd: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, bool))
    servo_lag_since_s: float = math.nan  # s, timer: the servo away from its command


def replaced(state: GuidanceState, **changes) -> GuidanceState:
    """dataclasses.replace for the state without re-running __init__ over its ~45 fields
    (~50 us a call, several calls a step at 25 Hz): a shallow copy with the changes.
    The state is never mutated, so sharing the unchanged fields is safe."""
    unknown = changes.keys() - state.__dict__.keys()
    if unknown:
        raise TypeError(f"GuidanceState has no field(s) {sorted(unknown)}")
    new = object.__new__(GuidanceState)
    new.__dict__ = {**state.__dict__, **changes}
    return new


def entered(state: GuidanceState, phase: str, t: float, **changes) -> GuidanceState:
    """The state at the start of `phase`: phase-local memory cleared."""
    assert phase in PHASES, phase
    cleared = dict(
        substage=0, sweep_x_rad=np.zeros(0), sweep_v=np.zeros(0), sweep_up=np.zeros(0),
        sweep_start_rad=math.nan,
        sweep_turns=0,
        leg_goal_m=math.inf, leg_travel_m=0.0, window_t=np.zeros(0), window_v=np.zeros(0),
        peak_level_v=0.0,
        stall_since_s=math.nan, switch_since_s=math.nan, equal_since_s=math.nan,
        dim_since_s=math.nan, overhead_probe=False, trend=TrendBreakState(),
        trend_down=(), sidestep_left_m=0.0, centring_p_prev_m_s=np.zeros(0))
    if phase == "arpd" and state.phase == "advance":  # a new approach: a fresh integral
        cleared["centring_integral_m_s"] = np.zeros(2)
    cleared.update(changes)
    return replaced(state, phase=phase, phase_t0_s=t,
                    history=state.history + ((phase, t),), **cleared)


def condition_start_s(since_s: float, condition: bool, t: float) -> float:
    """s, start time of a condition that holds now; nan when it does not."""
    if not condition:
        return math.nan
    return t if math.isnan(since_s) else since_s


def held_for(since_s: float, t: float, duration_s: float) -> bool:
    """Whether a condition started at since_s (condition_start_s) has held duration_s."""
    return not math.isnan(since_s) and t - since_s >= duration_s - 1e-9


def observed(state: GuidanceState, params: GuidanceParams, obs: Observation) -> GuidanceState:
    """Updates what every phase needs: filters, unwrapped yaw, first-step memory."""
    if math.isnan(state.altitude_ref_m):
        return replaced(
            state, phase_t0_s=obs.t, history=state.history + ((state.phase, obs.t),),
            altitude_ref_m=obs.est.altitude_m, filtered_v=obs.v.copy(),
            yaw_prev_rad=obs.est.yaw_rad, yaw_unwrapped_rad=obs.est.yaw_rad,
            yaw_target_rad=obs.est.yaw_rad, tilt_prev_rad=obs.tilt)
    alpha = 1.0 - math.exp(-obs.dt / params.reading_filter_tau_s)
    yaw_step = wrap_angle(obs.est.yaw_rad - state.yaw_prev_rad)
    return replaced(
        state, filtered_v=state.filtered_v + alpha * (obs.v - state.filtered_v),
        position_xy_m=state.position_xy_m + obs.dt * world_from_heading_xy(
            obs.est.v_H[:2], obs.est.yaw_rad),
        yaw_prev_rad=obs.est.yaw_rad, yaw_step_rad=yaw_step,
        yaw_unwrapped_rad=state.yaw_unwrapped_rad + yaw_step,
        tilt_step_rad=obs.tilt - state.tilt_prev_rad, tilt_prev_rad=obs.tilt)


def at_light_time(now: float, step: float, obs: Observation, latency_s: float) -> float:
    """A quantity (yaw, tilt) when the light in this step's reading arrived, latency_s
    ago: extrapolated back along its last step (the sweeps turn at constant rate)."""
    return now - step * latency_s / obs.dt
