"""Photodiode guidance laws as pure functions: ArPD-N, SPD, MPD and AIRA.

The law is a state machine. ``guidance_step`` takes the previous GuidanceState, the
photodiode (PD) readings, the measured servo tilt and the drone's own estimate of
itself, and returns a new state and a Command; it never changes its inputs, so a
Drake LeafSystem can keep the state in an abstract discrete state and call it at a
fixed rate (systems/guidance/guidance.py).

What the law reads off the PDs (sweep fits, window slopes, the tilt rate law, the ArPD
vector and gradient) are pure functions in aira_drake/guidance/light_estimates.py; this module
holds the tuning, the state and the state machine.

Frames: body B (x forward, y left, z up, origin at the CoM); heading frame H
(yaw-aligned, z up). The PD positions are used in H as if B were level (roll and
pitch stay within a few degrees at these speeds). Velocities in a Command are in H.

Phases (PHASES), in the order AIRA runs them (paper, "Proposed Motorized PD Approach"):

- ``yaw_sweep``: hover and spin 360 deg, logging the single (motorized or fixed) PD
  with the servo at ``sweep_tilt_rad``. The sweep is a virtual ArPD ("the drone can
  create a virtual array by turning"): the first harmonic of the reading against the
  PD's azimuth points to the light for any lobe symmetric about it.
- ``face_max``: turn so that the PD faces the azimuth of the maximum.
- ``tilt_sweep``: (motorized PD) sweep the tilt 0 -> 90 deg, then hold the tilt of the
  maximum.
- ``advance``: fly towards the light at constant altitude while raising the tilt with
  the growth of the intensity (``tilt_rate_rad_s``). AIRA leaves for ``arpd`` when the
  downward PDs catch up with the motorized one; any law re-sweeps when the intensity
  stops growing (overshoot, heading error) or, for SPD/MPD, after each leg.
- ``arpd``: centre over the light with the array of downward PDs (ArPD-N all along;
  AIRA with all three, motorized at 90 deg), altitude held.
- ``descend``: the readings are equal: descend, still centring gently; below the
  altitude where the PDs saturate, commit.
- ``landed``: within ``landed_altitude_m`` of the surface; keep pressing down (the plant
  or the episode runner detects the rest). Terminal.
- ``lost``: nothing above the noise floor after a full sweep (or, ArPD-N, for
  ``lost_after_s``), ``search_retries`` times over: hover in place. Terminal; the
  episode ends as lost.
- ``hold``: a sensor looks broken (a reading stuck, the array inconsistent, the servo
  not following; aira_drake.guidance.fault_detection): hover, climbing back to the cruise
  altitude, until it looks healthy again, then search again (a retry).
- ``aborted``: the sensor did not recover within ``sensor_fault_timeout_s``, or it
  did with no retry left: hover in place, deliberately giving up. Terminal.

Retries follow ArduPilot's precision-landing state machine (AC_PrecLand_StateMachine:
when the target is lost, retry a bounded number of times, then a failsafe that stops
and hovers) with PX4's count (PLD_MAX_SRCH = 3 search attempts): each time the law
would end ``lost``, or a ``hold`` clears, it starts the search over (ArPD-N: waits
another ``lost_after_s`` in ``arpd``) while retries are left; retries are counted over
the whole episode, not reset by finding the light.

ArPD-N starts in ``arpd``; the others start in ``yaw_sweep``.

Levels: the paper's method "relies on light gradients or changes, rather than absolute
intensities" (section "Landing Station and Light Field Generation"). Detection uses the
contrast of a sweep, never an absolute level; every level and ratio (switch rule,
equal readings, centring speed) is taken above ``GuidanceState.background_v``, which
each side-facing yaw sweep measures where the PD faces away from the light
(``sweep_background_v``); it starts at the OPT101 dark output.

SPD and MPD are the paper's single-PD baselines. In the paper a single PD "cannot
accurately guide the drone to land during the last leg" (section "Line of Sight
Evaluation": metrics for it are not reported) because of the drone's drift in the
close regime. Here they step in legs and stop on a range estimate (see
``_after_face_max`` and ``_after_tilt_sweep``) and then descend blind; in an ideal
drift-free simulation they may still land close, which says nothing about hardware.
"""

import dataclasses
import math

import numpy as np

# arpd_direction_H is not used by the law; it stays importable from here as part of
# what the module offers (the paper's ArPD vector).
from aira_drake.guidance.light_estimates import (arpd_direction_H, arpd_gradient_H,  # noqa: F401
                                        best_tilt_from_ratio, fit_tilt_sweep,
                                        fit_yaw_sweep, relative_spread,
                                        sweep_background_v, sweep_direction_error_rad,
                                        tilt_rate_rad_s,
                                        window_slope)
from aira_drake.guidance import fault_detection
from aira_drake.frames import wrap_angle
from aira_drake.guidance import rigs
from aira_drake.guidance.rigs import Rig, horizontal_direction_B, validate_rig
from aira_drake.guidance.trend_break import TrendBreakState, trend_break_step

PHASES: tuple[str, ...] = ("yaw_sweep", "face_max", "tilt_sweep", "advance", "arpd",
                           "descend", "landed", "lost", "hold", "aborted")
TERMINAL_PHASES: tuple[str, ...] = ("landed", "lost", "aborted")

HALF_PI = 0.5 * math.pi


@dataclasses.dataclass
class GuidanceParams:
    """Tuning of the laws, for a palm-sized drone flying at about 1 m."""

    # Paper, "Reorienting Towards Landing Station": while advancing, a jump of the
    # intensity above its polynomial trend means the drone has come into line of sight
    # of the bulb (an opening reached): stop and sweep yaw and tilt again.
    # (aira_drake.guidance.trend_break holds the detector and its tuning.)
    detect_los_jump: bool = True

    # --- Motion ---------------------------------------------------------------
    # m/s, advance speed: indoors, small drones fly 0.5-1 m/s; slow enough that the
    # velocity loop (~0.3 s) overshoots by < 0.2 m when the law stops.
    cruise_speed_m_s: float = 0.5
    # rad/s, 4 s per turn: 100 samples per sweep at the 25 Hz guidance rate.
    yaw_sweep_rate_rad_s: float = 0.5 * math.pi
    yaw_rate_max_rad_s: float = 1.5  # rad/s, heading changes outside the sweep
    yaw_gain_1_s: float = 3.0  # 1/s, heading hold: yaw rate = gain * heading error
    # rad/s, 45 deg/s: 2 s per tilt sweep, one sample per 1.8 deg at 25 Hz; far below
    # an SG90's ~10 rad/s so the servo follows the ramp.
    tilt_sweep_rate_rad_s: float = math.radians(45.0)
    # m/s, final descent: ~4 s from 1 m, within the paper's 7 s final legs.
    descend_speed_m_s: float = 0.25
    altitude_gain_1_s: float = 1.5  # 1/s, altitude hold: vz = gain * altitude error
    vertical_speed_max_m_s: float = 0.4  # m/s, clip of the altitude-hold vz
    # --- Sensing (OPT101 + ADC) ------------------------------------------------
    dark_v: float = 7.5e-3  # V, OPT101 output with no light (datasheet: ~7.5 mV)
    noise_rms_v: float = 300e-6  # V rms, OPT101 dark output noise (datasheet)
    adc_lsb_v: float = 125e-6  # V, ADS1115 LSB at +/-4.096 V full scale
    noise_floor_lsb: float = 3.0  # LSB: a signal must exceed this many LSB to count
    saturation_v: float = 3.6  # V, just below the OPT101's ~3.7 V swing at 5 V supply
    # s, EMA of the readings for the array laws: averages ~5 samples at 25 Hz while
    # lagging the motion by only ~2 cm at 0.3 m/s.
    reading_filter_tau_s: float = 0.1
    # --- Sweeps ---------------------------------------------------------------
    sweep_bins: int = 36  # yaw bins (10 deg) equalising the weight of each azimuth
    sweep_tilt_rad: float = 0.0  # rad, servo during yaw sweeps: side-facing, longest range
    tilt_tolerance_rad: float = math.radians(3.0)  # rad, servo "arrived"
    heading_tolerance_rad: float = math.radians(3.0)  # rad, heading "arrived"
    face_timeout_s: float = 5.0  # s, give up turning (keep going with the heading reached)
    # rad, after a yaw sweep without contrast, light counts as "under the drone" only at
    # tilts above this: at 60 deg off the horizon a side-facing PD still reads half.
    overhead_min_tilt_rad: float = math.radians(60.0)
    # A faint light (far away, or only walls lit around a corner) gives a yaw sweep whose
    # fitted direction is uncertain (light_estimates.sweep_direction_error_rad): keep
    # turning, up to max_sweep_turns, until the standard error is within this. 3 deg:
    # a 2-sigma heading error then drifts 0.4 m sideways in ~4 m.
    sweep_direction_tolerance_rad: float = math.radians(3.0)
    max_sweep_turns: int = 3  # each turn costs 4 s; 3 turns cut the error by sqrt(3)
    # m, the room the law assumes on either side of its path (half a 0.8 m door, the
    # narrowest opening it should pass): an advance ends for a new sweep before a
    # 2-sigma heading error can drift this far sideways, so a faint, uncertain
    # direction is flown in short legs and re-measured as the light grows.
    assumed_side_clearance_m: float = 0.4
    # Daylight: when a side-facing yaw sweep's level away from the light stands this
    # many times its contrast above dark, ambient light dominates the readings. Its tilt
    # dependence (sky above, darker ground below: volts against the bulb's millivolts)
    # would then put the tilt sweep's maximum at the sky, so the motorized PD also
    # sweeps its tilt facing away from the light and the law reads the difference
    # (toward - away): the uniform sky and ground cancel, the bulb does not.
    ambient_contrast_ratio: float = 10.0
    # --- Advance (single-PD phase of AIRA and MPD) ---------------------------
    # E ~ 1/d^n along the approach: 2 for a PD aimed at a point source whose intensity
    # does not change over the approach (the hint d(tilt)/dt = tan(tilt)/n d(lnE)/dt).
    irradiance_distance_exponent: float = 2.0
    # s, least-squares window for d(ln E)/dt: 25 samples at 25 Hz; the slope's noise
    # falls as window^-1.5 while the lag grows only as window/2.
    slope_window_s: float = 1.0
    min_track_tilt_rad: float = math.radians(3.0)  # rad, tan(0) = 0 would freeze the tilt
    # 1/s, AIRA: pull of the tilt towards the best tilt implied by the ratio of the
    # downward PDs to the motorized one (best_tilt_from_ratio); 1/s corrects a tilt error
    # in ~1 s, slower than the 25 Hz noise, faster than the ~3 deg/s the best tilt moves.
    tilt_correction_gain_1_s: float = 1.0
    # V above dark at which the downward PDs' ratio gets half weight (10 x the noise rms:
    # the ratio is then good to a few percent).
    ratio_half_weight_v: float = 3e-3
    stall_drop_fraction: float = 0.1  # the window mean fell 10 % below its peak...
    stall_sigma: float = 4.0  # ...and by more than this many standard errors of the mean
    stall_time_s: float = 0.5  # s, for this long: stop and sweep again
    advance_max_s: float = 30.0  # s, re-sweep at least this often (heading drift)
    # Switch to the array when mean(downward) >= switch_ratio * motorized. For a point
    # source and cosine PDs an aimed PD reads d/h times a downward one at the same
    # place, so the paper's literal "exceeds" (ratio 1) only happens overhead in an
    # ideal field; the downward PDs also sit 6 cm behind the motorized one (~10 % less
    # light at r ~ h/2). 0.8 switches at a ground distance of ~0.5 h, inside the ArPD3
    # range (h: height above the light).
    switch_ratio: float = 0.8
    switch_hold_s: float = 0.2  # s, the switch condition must hold this long
    # --- Array (ArPD) ---------------------------------------------------------
    # 1/s, centring gain on the displacement estimate; with a ~0.3 s velocity loop the
    # closed loop is damped (zeta ~ 0.9) and settles in ~4 s.
    arpd_gain: float = 0.8
    arpd_speed_max_m_s: float = 0.3  # m/s, clip of the centring speed
    # 1/s, integral of the centring command (k_i / k_p): the flight controller tracks
    # its *estimated* velocity, so a bias b of that estimate (drift) leaves a P-only
    # centring b / arpd_gain off the light (4 cm at 3 cm/s) and the readings never
    # equal. The integral settles at b; arpd_gain / 4 makes r'' + k r' + k_i r = 0
    # critically damped (~5 s to absorb a bias step).
    arpd_integral_rate_1_s: float = 0.2
    arpd_integral_max_m_s: float = 0.1  # m/s, clamp: a few times the drift expected
    # m/s, integrate only while the P command is below this (conditional anti-windup:
    # not during the approach, where it would wind up and overshoot); twice the
    # ~3 cm/s bias expected over an episode (Disturbances.velocity_drift_m_s_sqrt_s).
    arpd_integral_below_m_s: float = 0.06
    # (m + 3) for an order-m Lambertian source seen by downward PDs: grad ln E =
    # -(m + 3) r / d^2; the bulb is close to m = 1.
    arpd_log_gradient_factor: float = 4.0
    # m, the light below the surface the altimeter sees (scene: bulb 5 cm under the
    # pad's top face).
    source_depth_m: float = 0.05
    # Relative spread (max - min) / mean of the array readings counted as "equal":
    # ~0.24 r/h^2 for the 4 cm triangle, so 1 % is within ~4 cm at 1 m, 10 x the
    # relative noise at 0.3 V.
    equal_tolerance: float = 0.01
    equal_hold_s: float = 0.3  # s, readings equal this long before descending
    descend_centring_fraction: float = 0.5  # of arpd_gain while descending ("gently")
    descend_exit_factor: float = 3.0  # spread > factor * tolerance: stop descending
    # m, below this (or when any PD saturates, below ~0.3 m) the descent is committed.
    commit_altitude_m: float = 0.35
    landed_altitude_m: float = 0.05  # m, CoM above the surface: skids about to touch
    lost_after_s: float = 2.0  # s, nothing above the noise floor this long
    # --- Single-PD legs (SPD, MPD) ---------------------------------------------
    single_pd_step_fraction: float = 0.8  # of the range estimate flown per leg
    single_pd_max_step_m: float = 2.0  # m, longest leg between sweeps
    single_pd_stop_radius_m: float = 0.08  # m, range estimate below which it descends
    leg_approach_gain_1_s: float = 1.5  # 1/s, speed = gain * distance left on the leg
    # --- Faults (retries, hold, abort) ------------------------------------------
    search_retries: int = 3  # searches after the first (PX4 PLD_MAX_SRCH: 3)
    # s, a reading unchanged to the LSB this long is stuck (25 samples at 25 Hz; see
    # fault_detection.stuck_photodiodes for why noise makes that impossible when live).
    stuck_window_s: float = 1.0
    # One downward PD at the noise floor while another reads this many floors: the
    # array is inconsistent (fault_detection.inconsistent_array).
    inconsistency_ratio: float = 30.0
    # s, servo away from its command this long: it is not following. An SG90 covers
    # 90 deg in 0.15 s; the tilt sweep's 45 deg/s ramp lags by ~1 deg.
    servo_fault_s: float = 1.0
    # s, hold at most this long for a sensor to look healthy again, then abort (PX4
    # PLD_BTOUT, the landing-target timeout, is 5 s).
    sensor_fault_timeout_s: float = 5.0

    def noise_floor_v(self) -> float:
        """V above dark (or contrast) below which a reading counts as noise."""
        return self.noise_floor_lsb * self.adc_lsb_v


@dataclasses.dataclass
class Estimate:
    """What the drone knows about itself (IMU, optical flow, altimeter)."""

    altitude_m: float  # m, CoM above the surface below it (altimeter)
    yaw_rad: float  # rad, heading of x_B about world z
    v_H: np.ndarray  # (3,) m/s, velocity in H
    # The world's up direction in B (IMU attitude): what a PD facing n_B sees of a sky
    # brighter than the ground goes with n_B . up_B (GuidanceParams.ambient_contrast_ratio).
    up_B: np.ndarray = dataclasses.field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))


@dataclasses.dataclass
class Command:
    """Setpoints for the flight controller and the servo."""

    v_H: np.ndarray  # (3,) m/s, velocity setpoint in H
    yaw_rate_rad_s: float  # rad/s
    tilt_rad: float  # rad, servo command (0 side-facing .. pi/2 downward)
    phase: str  # one of PHASES


@dataclasses.dataclass
class GuidanceState:
    """Everything the law remembers; plain data, deep-copyable, never mutated."""

    phase: str
    phase_t0_s: float = math.nan  # s, when the phase was entered
    history: tuple = ()  # ((phase, t_enter_s), ...)
    substage: int = 0  # within a sweep: 0 servo moving to the start, 1 sweeping, 2 (tilt) to max
    altitude_ref_m: float = math.nan  # m, altitude held outside the descent
    filtered_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V, EMA
    yaw_prev_rad: float = math.nan  # rad, last yaw estimate
    yaw_unwrapped_rad: float = math.nan  # rad, yaw without 2 pi jumps
    yaw_target_rad: float = math.nan  # rad, heading to hold
    sweep_start_rad: float = math.nan  # rad, unwrapped yaw where the yaw sweep started
    sweep_x_rad: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # az / tilt
    sweep_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V, readings
    sweep_turns: int = 0  # full turns in this yaw sweep so far
    # m, longest advance the last yaw sweep's heading error allows (see
    # GuidanceParams.assumed_side_clearance_m); kept across face_max and tilt_sweep.
    heading_leg_m: float = math.inf
    # Ambient-dominated readings (GuidanceParams.ambient_contrast_ratio): the tilt sweep
    # facing away from the light logs (away_tilt_rad, away_up, away_v), the motorized
    # PD's normal . up and reading, and fits the daylight model v = a + b (n . up)
    # (ambient_ab_v: uniform sky over a uniform ground seen by a cosine PD), the zero
    # of every level from then on, whatever the PD's tilt and the drone's attitude.
    ambient_mode: bool = False
    away_tilt_rad: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    away_up: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    away_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V
    ambient_ab_v: tuple = ()  # (a, b) V
    tilt_cmd_rad: float = 0.0  # rad, servo command
    # V, reading without the light's direct path (dark + ambient + diffuse), the zero of
    # every level and ratio; from the back half of side-facing yaw sweeps, else dark_v.
    background_v: float = math.nan
    best_tilt_rad: float = math.nan  # rad, from the last tilt sweep
    range_est_m: float = math.nan  # m, single-PD range estimate
    leg_goal_m: float = math.inf  # m, distance to fly in this advance leg
    leg_travel_m: float = 0.0  # m, flown in this leg
    window_t: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # s
    window_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V above dark
    peak_level_v: float = 0.0  # V, highest window mean in this leg
    stall_since_s: float = math.nan  # s, timers: nan when not running
    switch_since_s: float = math.nan
    equal_since_s: float = math.nan
    dim_since_s: float = math.nan
    # The tilt sweep checks for light under the drone after a yaw sweep without contrast.
    overhead_probe: bool = False
    trend: TrendBreakState = TrendBreakState()  # the jump detector, reset per phase
    los_jumps: tuple = ()  # s, times at which a line-of-sight jump stopped an advance
    # Faults: searches started over (retries), and every hold as (t, reason).
    retries: int = 0
    retry_times: tuple = ()  # s
    holds: tuple = ()  # ((t_s, reason), ...)
    abort_reason: str = ""
    # The stuck-reading detector (fault_detection.track_words): each PD's reading when it
    # last changed by half an ADC step or more, and when.
    word_v: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # V
    word_since_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))  # s
    last_tilt_cmd_rad: float = math.nan  # rad, the servo command of the previous step
    # m/s in H, integral of the ArPD centring command (GuidanceParams.arpd_integral_*)
    centring_integral_m_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    servo_lag_since_s: float = math.nan


@dataclasses.dataclass(frozen=True)
class _Obs:
    """One step's inputs."""

    v: np.ndarray  # (N,) V raw readings
    tilt: float  # rad, measured servo tilt
    est: Estimate
    t: float  # s
    dt: float  # s


@dataclasses.dataclass(frozen=True)
class _Roles:
    """Which PD does what under the rig's law."""

    law: str
    single: int | None  # the PD the sweeps and the advance read
    down: tuple  # fixed downward PDs
    array: tuple  # PDs used as an array in arpd/descend
    single_az_rad: float  # rad, azimuth in B of the single PD's outward direction
    motorized: bool  # the single PD rides the servo
    frames: rigs.RigFrames  # the PDs' positions and tilt-dependent normals in B


# The roles of the rig last stepped (id -> (rig, roles)): a step needs them, and a
# rig's mounts do not change during an episode, so they are worked out once.
_ROLES_CACHE: dict = {}


def _roles(rig: Rig) -> _Roles:
    cached = _ROLES_CACHE.get(id(rig))
    if cached is not None and cached[0] is rig:
        return cached[1]
    roles = _make_roles(rig)
    _ROLES_CACHE.clear()  # one rig at a time; never keeps a stale id alive
    _ROLES_CACHE[id(rig)] = (rig, roles)
    return roles


def _make_roles(rig: Rig) -> _Roles:
    n = len(rig.mounts)
    frames = rigs.RigFrames(rig)
    if rig.law == "arpd":
        return _Roles("arpd", None, tuple(range(n)), tuple(range(n)), 0.0, False, frames)
    single = next((i for i, m in enumerate(rig.mounts) if m.motorized), 0)
    u = horizontal_direction_B(rig.mounts[single])
    az = math.atan2(u[1], u[0])
    down = tuple(i for i in range(n) if i != single) if rig.law == "aira" else ()
    array = tuple(range(n)) if rig.law == "aira" else ()
    return _Roles(rig.law, single, down, array, az, rig.mounts[single].motorized, frames)


# ----------------------------------------------------------------------------------
# State machine.
# ----------------------------------------------------------------------------------


def initial_guidance_state(rig: Rig, params: GuidanceParams) -> GuidanceState:
    """The state before the first step: ArPD-N starts centring, the others sweeping."""
    validate_rig(rig)
    if params.sweep_bins < 3:
        raise ValueError(f"sweep_bins must be >= 3, got {params.sweep_bins}")
    return GuidanceState(phase="arpd" if rig.law == "arpd" else "yaw_sweep",
                         tilt_cmd_rad=params.sweep_tilt_rad, background_v=params.dark_v)


def _replace(state: GuidanceState, **changes) -> GuidanceState:
    """dataclasses.replace for the state without re-running __init__ over its ~60 fields
    (~50 us a call, several calls a step at 25 Hz): a shallow copy with the changes.
    The state is never mutated, so sharing the unchanged fields is safe."""
    unknown = changes.keys() - state.__dict__.keys()
    if unknown:
        raise TypeError(f"GuidanceState has no field(s) {sorted(unknown)}")
    new = object.__new__(GuidanceState)
    new.__dict__ = {**state.__dict__, **changes}
    return new


def _enter(state: GuidanceState, phase: str, t: float, **changes) -> GuidanceState:
    """The state at the start of `phase`: phase-local memory cleared."""
    assert phase in PHASES, phase
    cleared = dict(
        substage=0, sweep_x_rad=np.zeros(0), sweep_v=np.zeros(0), sweep_start_rad=math.nan,
        sweep_turns=0,
        leg_goal_m=math.inf, leg_travel_m=0.0, window_t=np.zeros(0), window_v=np.zeros(0), peak_level_v=0.0,
        stall_since_s=math.nan, switch_since_s=math.nan, equal_since_s=math.nan,
        dim_since_s=math.nan, overhead_probe=False, trend=TrendBreakState())
    if phase == "arpd" and state.phase == "advance":  # a new approach: a fresh integral
        cleared["centring_integral_m_s"] = np.zeros(2)
    cleared.update(changes)
    return _replace(state, phase=phase, phase_t0_s=t,
                               history=state.history + ((phase, t),), **cleared)


def _timer(since: float, condition: bool, t: float) -> float:
    """Start time of a condition that holds now, nan when it does not."""
    if not condition:
        return math.nan
    return t if math.isnan(since) else since


def _held(since: float, t: float, duration: float) -> bool:
    return not math.isnan(since) and t - since >= duration - 1e-9


def _observe(state: GuidanceState, params: GuidanceParams, obs: _Obs) -> GuidanceState:
    """Updates what every phase needs: filters, unwrapped yaw, first-step memory."""
    if math.isnan(state.altitude_ref_m):
        return _replace(
            state, phase_t0_s=obs.t, history=((state.phase, obs.t),),
            altitude_ref_m=obs.est.altitude_m, filtered_v=obs.v.copy(),
            yaw_prev_rad=obs.est.yaw_rad, yaw_unwrapped_rad=obs.est.yaw_rad,
            yaw_target_rad=obs.est.yaw_rad)
    alpha = 1.0 - math.exp(-obs.dt / params.reading_filter_tau_s)
    return _replace(
        state, filtered_v=state.filtered_v + alpha * (obs.v - state.filtered_v),
        yaw_prev_rad=obs.est.yaw_rad,
        yaw_unwrapped_rad=state.yaw_unwrapped_rad
        + wrap_angle(obs.est.yaw_rad - state.yaw_prev_rad))


def _height_above_light_m(params: GuidanceParams, obs: _Obs) -> float:
    return max(obs.est.altitude_m + params.source_depth_m, 1e-3)


def _clip(x: float, lo: float, hi: float) -> float:
    """np.clip for one float (np.clip costs ~10 us a call; this runs at 25 Hz)."""
    return min(max(float(x), lo), hi)


def _command(params, state, obs, v_xy=(0.0, 0.0), vz=None, yaw_rate=None, tilt=None):
    """A Command; defaults: hover, hold the altitude, the heading and the tilt."""
    if vz is None:
        vz = _clip(params.altitude_gain_1_s * (state.altitude_ref_m - obs.est.altitude_m),
                   -params.vertical_speed_max_m_s, params.vertical_speed_max_m_s)
    if yaw_rate is None:
        yaw_rate = _heading_hold_rate(params, state.yaw_target_rad, obs.est.yaw_rad)
    return Command(v_H=np.array([v_xy[0], v_xy[1], vz], float), yaw_rate_rad_s=float(yaw_rate),
                   tilt_rad=float(state.tilt_cmd_rad if tilt is None else tilt),
                   phase=state.phase)


def _heading_hold_rate(params: GuidanceParams, target: float, yaw: float) -> float:
    if math.isnan(target):
        return 0.0
    return _clip(params.yaw_gain_1_s * wrap_angle(target - yaw),
                 -params.yaw_rate_max_rad_s, params.yaw_rate_max_rad_s)


# --- yaw_sweep ------------------------------------------------------------------


def _step_yaw_sweep(rig, params, roles, s, obs):
    if s.substage == 0:
        if roles.motorized and abs(obs.tilt - params.sweep_tilt_rad) > params.tilt_tolerance_rad:
            return s, _command(params, s, obs, yaw_rate=0.0, tilt=params.sweep_tilt_rad)
        s = _replace(s, substage=1, sweep_start_rad=s.yaw_unwrapped_rad)
    s = _replace(
        s, sweep_x_rad=np.append(s.sweep_x_rad, s.yaw_unwrapped_rad + roles.single_az_rad),
        sweep_v=np.append(s.sweep_v, obs.v[roles.single]))
    turns = int(abs(s.yaw_unwrapped_rad - s.sweep_start_rad) // (2.0 * math.pi))
    if turns > s.sweep_turns:
        s = _replace(s, sweep_turns=turns)
        if turns >= params.max_sweep_turns or _sweep_direction_error_rad(params, s) \
                <= params.sweep_direction_tolerance_rad:
            s = _after_yaw_sweep(params, roles, s, obs)
            return s, _command(params, s, obs, yaw_rate=0.0)
    return s, _command(params, s, obs, yaw_rate=params.yaw_sweep_rate_rad_s,
                       tilt=params.sweep_tilt_rad)


def _sweep_direction_error_rad(params, s) -> float:
    fit = fit_yaw_sweep(s.sweep_x_rad, s.sweep_v, params.sweep_bins)
    noise_v = math.hypot(params.noise_rms_v, params.adc_lsb_v / math.sqrt(12.0))
    return sweep_direction_error_rad(fit, s.sweep_v.size, noise_v)


def _heading_leg_m(params, direction_error_rad: float) -> float:
    """m, how far a heading this uncertain may be flown (assumed_side_clearance_m)."""
    spread = 2.0 * direction_error_rad
    if spread >= 0.5 * math.pi:
        return params.assumed_side_clearance_m
    return params.assumed_side_clearance_m / max(math.tan(spread), 1e-9)


def _after_yaw_sweep(params, roles, s, obs):
    """face_max when the sweep shows direction. Otherwise the light may be under the
    drone (a side-facing PD does not see it there): a motorized PD sweeps its tilt,
    which ends in lost if that shows nothing either; the 45 deg SPD descends if it
    reads light, else lost."""
    fit = fit_yaw_sweep(s.sweep_x_rad, s.sweep_v, params.sweep_bins)
    floor = params.noise_floor_v()
    if roles.motorized and params.sweep_tilt_rad <= params.tilt_tolerance_rad:
        background = sweep_background_v(s.sweep_x_rad, s.sweep_v, params.sweep_bins)
        s = _replace(s, background_v=max(background, params.dark_v))
    directional = 2.0 * fit.amplitude_v >= floor
    if roles.motorized and params.sweep_tilt_rad <= params.tilt_tolerance_rad:
        ambient = (s.background_v - params.dark_v
                   > params.ambient_contrast_ratio * 2.0 * fit.amplitude_v)
        s = _replace(s, ambient_mode=ambient, ambient_ab_v=())
    s = _replace(s, heading_leg_m=_heading_leg_m(
        params, _sweep_direction_error_rad(params, s)) if directional else math.inf)
    if directional:
        level = max(fit.offset_v - params.dark_v, floor)
        return _enter(s, "face_max", obs.t,
                      yaw_target_rad=wrap_angle(fit.angle_rad - roles.single_az_rad),
                      range_est_m=fit.amplitude_v / level * _height_above_light_m(params, obs))
    if roles.motorized:  # maybe the light is under the drone: the tilt sweep decides
        return _enter(s, "tilt_sweep", obs.t, yaw_target_rad=obs.est.yaw_rad,
                      overhead_probe=True)
    if fit.offset_v - params.dark_v >= floor:  # SPD: bright, no direction: overhead
        return _enter(s, "descend", obs.t)
    return _lost_or_retry(params, roles, s, obs.t)


# --- face_max -------------------------------------------------------------------


def _step_face_max(rig, params, roles, s, obs):
    error = wrap_angle(s.yaw_target_rad - obs.est.yaw_rad)
    if (abs(error) <= params.heading_tolerance_rad
            or obs.t - s.phase_t0_s >= params.face_timeout_s):
        s = _after_face_max(params, roles, s, obs)
        return s, _command(params, s, obs)
    return s, _command(params, s, obs, tilt=params.sweep_tilt_rad)


def _after_face_max(params, roles, s, obs):
    """Motorized: sweep the tilt. SPD: a leg towards the light, or descend when the
    sweep's relative contrast (= r/h for the 45 deg PD) says it is overhead."""
    if roles.motorized:
        return _enter(s, "tilt_sweep", obs.t)
    return _single_pd_leg(params, s, obs)


def _single_pd_leg(params, s, obs):
    if s.range_est_m < params.single_pd_stop_radius_m:
        return _enter(s, "descend", obs.t)
    goal = min(params.single_pd_step_fraction * s.range_est_m, params.single_pd_max_step_m,
               s.heading_leg_m)
    return _enter(s, "advance", obs.t, leg_goal_m=goal)


# --- tilt_sweep -----------------------------------------------------------------


def _step_tilt_sweep(rig, params, roles, s, obs):
    if s.substage == 0:  # servo to the start of the sweep
        if obs.tilt > params.tilt_tolerance_rad:
            return s, _command(params, s, obs, tilt=0.0)
        s = _replace(s, substage=1, tilt_cmd_rad=0.0)
    if s.substage == 1:  # ramp up, logging
        s = _replace(
            s, sweep_x_rad=np.append(s.sweep_x_rad, obs.tilt),
            sweep_v=np.append(s.sweep_v, obs.v[roles.single]),
            tilt_cmd_rad=min(s.tilt_cmd_rad + params.tilt_sweep_rate_rad_s * obs.dt, HALF_PI))
        if s.tilt_cmd_rad >= HALF_PI and obs.tilt >= HALF_PI - params.tilt_tolerance_rad:
            if s.ambient_mode:  # turn away from the light and sweep back down
                s = _replace(s, substage=3, phase_t0_s=obs.t,
                                        yaw_target_rad=wrap_angle(s.yaw_target_rad + math.pi),
                                        away_tilt_rad=np.zeros(0), away_up=np.zeros(0),
                                        away_v=np.zeros(0), ambient_ab_v=())
                return s, _command(params, s, obs)
            return _hold_tilt_sweep_max(params, roles, s, obs, s.sweep_v,
                                        background_v=s.background_v)
        return s, _command(params, s, obs)
    if s.substage in (3, 5):  # turning away (3) or back (5) at a fixed tilt
        if not _turned(params, s, obs):
            return s, _command(params, s, obs)
        if s.substage == 5:
            away = np.interp(s.sweep_x_rad, s.away_tilt_rad, s.away_v)
            return _hold_tilt_sweep_max(params, roles, s, obs, s.sweep_v - away,
                                        background_v=0.0)
        s = _replace(s, substage=4)
    if s.substage == 4:  # ramp down facing away, logging the ambient tilt profile
        n_B = roles.frames.normals_B(obs.tilt)[roles.single]
        s = _replace(
            s, away_tilt_rad=np.append(obs.tilt, s.away_tilt_rad),
            away_up=np.append(float(n_B @ obs.est.up_B), s.away_up),
            away_v=np.append(obs.v[roles.single], s.away_v),
            tilt_cmd_rad=max(s.tilt_cmd_rad - params.tilt_sweep_rate_rad_s * obs.dt, 0.0))
        if s.tilt_cmd_rad <= 0.0 and obs.tilt <= params.tilt_tolerance_rad:
            order = np.argsort(s.away_tilt_rad, kind="stable")
            A = np.column_stack([np.ones(s.away_up.size), s.away_up])
            (a, b), *_ = np.linalg.lstsq(A, s.away_v, rcond=None)
            s = _replace(s, substage=5, phase_t0_s=obs.t,
                                    away_tilt_rad=s.away_tilt_rad[order],
                                    away_v=s.away_v[order], ambient_ab_v=(float(a), float(b)),
                                    yaw_target_rad=wrap_angle(s.yaw_target_rad - math.pi))
        return s, _command(params, s, obs)
    if abs(obs.tilt - s.best_tilt_rad) <= params.tilt_tolerance_rad:  # holding the max
        s = _after_tilt_sweep(params, roles, s, obs)
    return s, _command(params, s, obs)


def _turned(params, s, obs) -> bool:
    """The heading reached yaw_target_rad (or the turn timed out)."""
    return (abs(wrap_angle(s.yaw_target_rad - obs.est.yaw_rad)) <= params.heading_tolerance_rad
            or obs.t - s.phase_t0_s >= params.face_timeout_s)


def _hold_tilt_sweep_max(params, roles, s, obs, profile_v, background_v: float):
    """After the sweep: servo to the tilt of the profile's maximum, or search again."""
    best, peak = fit_tilt_sweep(s.sweep_x_rad, profile_v)
    if _tilt_sweep_found_nothing(params, s, best, peak - background_v):
        s = _lost_or_retry(params, roles, s, obs.t)
        return s, _command(params, s, obs)
    s = _replace(s, substage=2, best_tilt_rad=best, tilt_cmd_rad=best)
    return s, _command(params, s, obs)


def _tilt_sweep_found_nothing(params, s, best: float, peak_above_v: float) -> bool:
    """No light near the best tilt; or, probing for light under the drone, light that
    is not under it (a light ahead would have shown in the yaw sweep)."""
    if peak_above_v < params.noise_floor_v():
        return True
    return s.overhead_probe and best < params.overhead_min_tilt_rad


def _after_tilt_sweep(params, roles, s, obs):
    """AIRA: advance. MPD: a leg of the range the tilt implies (r = h / tan(tilt)),
    or descend when that range is below the stop radius."""
    if roles.law == "aira":
        return _enter(s, "advance", obs.t, leg_goal_m=s.heading_leg_m)
    h = _height_above_light_m(params, obs)
    tan_best = math.tan(min(s.best_tilt_rad, HALF_PI - 1e-6))
    s = _replace(s, range_est_m=h / max(tan_best, 1e-6))
    return _single_pd_leg(params, s, obs)


# --- advance --------------------------------------------------------------------


def _backgrounds_v(roles, s, obs) -> np.ndarray:
    """(N,) V, each PD's reading without the light's direct path: background_v, or in
    daylight the fitted a + b (n . up) for its normal now (tilt and attitude)."""
    if not (s.ambient_mode and s.ambient_ab_v):
        return np.full(len(roles.frames.p_BP), s.background_v)
    a, b = s.ambient_ab_v
    return a + b * (roles.frames.normals_B(obs.tilt) @ obs.est.up_B)


def _single_and_down_levels(roles, s, background_v) -> tuple[float, float]:
    """(V, V): the single PD's and the downward PDs' mean filtered levels above their
    backgrounds."""
    f = s.filtered_v - background_v
    return float(f[roles.single]), float(np.mean(f[list(roles.down)]))


def _switch_to_array(params, roles, s, background_v) -> bool:
    """AIRA: the downward PDs read at least switch_ratio times the motorized one."""
    if roles.law != "aira":
        return False
    single, down = _single_and_down_levels(roles, s, background_v)
    return down >= params.noise_floor_v() and down >= params.switch_ratio * single


def _step_advance(rig, params, roles, s, obs):
    t, dt = obs.t, obs.dt
    keep = s.window_t > t - params.slope_window_s
    window_t = np.append(s.window_t[keep], t)
    background = _backgrounds_v(roles, s, obs)
    window_v = np.append(s.window_v[keep], obs.v[roles.single] - background[roles.single])
    slope, mean = window_slope(window_t, window_v)
    floor = params.noise_floor_v()
    tilt_cmd = s.tilt_cmd_rad
    if roles.motorized:
        rate = _tilt_tracking_rate(params, roles, s, obs, slope / mean if mean >= floor else 0.0,
                                   background)
        tilt_cmd = _clip(tilt_cmd + rate * dt, 0.0, HALF_PI)
    full = t - s.phase_t0_s >= params.slope_window_s
    peak = max(s.peak_level_v, mean) if full else s.peak_level_v
    drop = max(params.stall_drop_fraction * peak,
               params.stall_sigma * params.noise_rms_v / math.sqrt(window_v.size))
    s = _replace(
        s, window_t=window_t, window_v=window_v, tilt_cmd_rad=tilt_cmd, peak_level_v=peak,
        leg_travel_m=s.leg_travel_m + float(np.linalg.norm(obs.est.v_H[:2])) * dt,
        stall_since_s=_timer(s.stall_since_s, full and mean < peak - drop, t),
        switch_since_s=_timer(s.switch_since_s,
                              _switch_to_array(params, roles, s, background), t),
        dim_since_s=_timer(s.dim_since_s, full and mean < floor, t))
    if params.detect_los_jump and roles.law in ("aira", "mpd"):
        trend, jump = trend_break_step(s.trend, t, float(obs.v[roles.single]))
        s = _replace(s, trend=trend)
        if jump is not None:
            nxt = _enter(s, "yaw_sweep", t, tilt_cmd_rad=params.sweep_tilt_rad,
                         los_jumps=s.los_jumps + (t,))
            return nxt, _command(params, nxt, obs)
    nxt = _advance_transition(params, roles, s, obs)
    if nxt is not None:
        return nxt, _command(params, nxt, obs)
    speed = params.cruise_speed_m_s
    if math.isfinite(s.leg_goal_m):
        speed = min(speed, max(params.leg_approach_gain_1_s * (s.leg_goal_m - s.leg_travel_m),
                               0.05))
    c, sn = math.cos(roles.single_az_rad), math.sin(roles.single_az_rad)
    return s, _command(params, s, obs, v_xy=(speed * c, speed * sn))


def _tilt_tracking_rate(params, roles, s, obs, dlnE_dt: float, background_v) -> float:
    """rad/s: the paper's feed-forward, tilt raised with the growth of the intensity,
    plus (AIRA) a pull towards the best tilt seen by the downward PDs.

    The feed-forward alone keeps sin(tilt) / sin(best tilt) constant (it integrates to
    sin(tilt) ~ E^(1/n)), so an error of the tilt sweep, large when the light is far and
    faint, never decays; the downward PDs rise above the noise within a few metres and
    then fix it.
    """
    rate = tilt_rate_rad_s(max(s.tilt_cmd_rad, params.min_track_tilt_rad), dlnE_dt,
                           params.irradiance_distance_exponent)
    if roles.down:
        single, down = _single_and_down_levels(roles, s, background_v)
        if down >= params.noise_floor_v() and single >= params.noise_floor_v():
            best = best_tilt_from_ratio(down / single, obs.tilt)
            weight = down**2 / (down**2 + params.ratio_half_weight_v**2)
            rate += weight * params.tilt_correction_gain_1_s * (best - obs.tilt)
    return _clip(rate, -params.tilt_sweep_rate_rad_s, params.tilt_sweep_rate_rad_s)


def _advance_transition(params, roles, s, obs):
    """The next phase when the advance ends, else None."""
    t = obs.t
    if _held(s.switch_since_s, t, params.switch_hold_s):
        return _enter(s, "arpd", t, yaw_target_rad=obs.est.yaw_rad, tilt_cmd_rad=HALF_PI)
    if (_held(s.stall_since_s, t, params.stall_time_s)
            or s.leg_travel_m >= s.leg_goal_m
            or t - s.phase_t0_s >= params.advance_max_s
            or _held(s.dim_since_s, t, params.lost_after_s)):
        return _enter(s, "yaw_sweep", t, tilt_cmd_rad=params.sweep_tilt_rad)
    return None


# --- arpd and descend -----------------------------------------------------------


def arpd_velocity_H(rig: Rig, params: GuidanceParams, readings_v, altitude_m: float,
                    indices=None, gain_scale: float = 1.0,
                    background_v: float | None = None) -> np.ndarray:
    """(2,) m/s centring velocity in H from the array readings.

    grad ln E = -(m + 3) r / d^2 for downward PDs under an order-m Lambertian source,
    so the displacement to the light is about grad(V)/(V - dark) * h^2 / (m + 3)
    (h = altitude + source depth): the speed falls as the readings become equal, and
    the loop gain does not change with the height. The level is taken above
    `background_v` (default: params.dark_v).
    """
    idx = tuple(range(len(rig.mounts))) if indices is None else tuple(indices)
    v = np.asarray(readings_v, float)[list(idx)]
    zero = params.dark_v if background_v is None else background_v
    level = float(v.mean()) - zero
    if level < params.noise_floor_v():
        return np.zeros(2)
    g_rel = arpd_gradient_H(rig, readings_v, idx) / level
    h = max(altitude_m + params.source_depth_m, 0.0)
    velocity = gain_scale * params.arpd_gain * g_rel * h * h / params.arpd_log_gradient_factor
    speed = float(np.linalg.norm(velocity))
    if speed > params.arpd_speed_max_m_s:
        velocity *= params.arpd_speed_max_m_s / speed
    return velocity


def _array_ready(params, roles, obs) -> bool:
    """The motorized PD of AIRA must face down before it joins the array."""
    return roles.law != "aira" or obs.tilt >= HALF_PI - params.tilt_tolerance_rad


def _step_arpd(rig, params, roles, s, obs):
    t = obs.t
    if not _array_ready(params, roles, obs):
        return s, _command(params, s, obs, tilt=HALF_PI)
    above = s.filtered_v - _backgrounds_v(roles, s, obs)  # (N,) V above each PD's zero
    f = above[list(roles.array)]
    level = float(f.mean())
    s = _replace(
        s, tilt_cmd_rad=HALF_PI,
        dim_since_s=_timer(s.dim_since_s, level < params.noise_floor_v(), t),
        equal_since_s=_timer(s.equal_since_s,
                             relative_spread(f, 0.0) <= params.equal_tolerance, t))
    if _held(s.dim_since_s, t, params.lost_after_s):
        s = (_enter(s, "yaw_sweep", t, tilt_cmd_rad=params.sweep_tilt_rad)
             if roles.law == "aira" else _lost_or_retry(params, roles, s, t))
        return s, _command(params, s, obs)
    if _held(s.equal_since_s, t, params.equal_hold_s):
        s = _enter(s, "descend", t)
        return s, _command(params, s, obs, vz=-params.descend_speed_m_s)
    v_xy = arpd_velocity_H(rig, params, above, obs.est.altitude_m, roles.array,
                           background_v=0.0)
    s, v_xy = _with_centring_integral(params, s, v_xy, obs.dt)
    return s, _command(params, s, obs, v_xy=v_xy)


def _with_centring_integral(params, s, v_p, dt, integrate: bool = True):
    """(state, v_p + the integral of the centring command, clamped). integrate=False
    holds it (committed descent: saturating PDs make the gradient meaningless)."""
    i = s.centring_integral_m_s
    if integrate and float(np.linalg.norm(v_p)) < params.arpd_integral_below_m_s:
        i = i + params.arpd_integral_rate_1_s * np.asarray(v_p) * dt
    n = float(np.linalg.norm(i))
    if n > params.arpd_integral_max_m_s:
        i = i * (params.arpd_integral_max_m_s / n)
    return _replace(s, centring_integral_m_s=i), v_p + i


def _step_descend(rig, params, roles, s, obs):
    t = obs.t
    if obs.est.altitude_m <= params.landed_altitude_m:
        s = _enter(s, "landed", t)
        return s, _command(params, s, obs, vz=-params.descend_speed_m_s)
    v_xy = np.zeros(2)
    if roles.array and _array_ready(params, roles, obs):
        above = s.filtered_v - _backgrounds_v(roles, s, obs)
        f = above[list(roles.array)]
        committed = (obs.est.altitude_m <= params.commit_altitude_m
                     or bool(np.any(obs.v[list(roles.array)] >= params.saturation_v)))
        spread = relative_spread(f, 0.0)
        if not committed and spread > params.descend_exit_factor * params.equal_tolerance:
            s = _enter(s, "arpd", t, altitude_ref_m=obs.est.altitude_m)
            return s, _command(params, s, obs)
        v_xy = arpd_velocity_H(rig, params, above, obs.est.altitude_m, roles.array,
                               gain_scale=params.descend_centring_fraction, background_v=0.0)
        s, v_xy = _with_centring_integral(params, s, v_xy, obs.dt, integrate=not committed)
    return s, _command(params, s, obs, v_xy=v_xy, vz=-params.descend_speed_m_s)


# --- terminal -------------------------------------------------------------------


def _step_landed(rig, params, roles, s, obs):
    return s, _command(params, s, obs, vz=-params.descend_speed_m_s, yaw_rate=0.0)


def _step_lost(rig, params, roles, s, obs):
    return s, _command(params, s, obs, yaw_rate=0.0)


def _step_aborted(rig, params, roles, s, obs):
    return s, _command(params, s, obs, yaw_rate=0.0, tilt=s.last_tilt_cmd_rad
                       if math.isfinite(s.last_tilt_cmd_rad) else None)


# --- faults: retry, hold, abort ---------------------------------------------------


def _search_again(params, roles, s, t):
    """The first phase of a new search, one retry used."""
    first = "arpd" if roles.law == "arpd" else "yaw_sweep"
    return _enter(s, first, t, tilt_cmd_rad=params.sweep_tilt_rad, retries=s.retries + 1,
                  retry_times=s.retry_times + (t,))


def _lost_or_retry(params, roles, s, t):
    if s.retries >= params.search_retries:
        return _enter(s, "lost", t)
    return _search_again(params, roles, s, t)


def _sensor_fault(rig, params, roles, s, obs) -> tuple[GuidanceState, str]:
    """(state with the detectors' memory updated, reason) where reason names the sensor
    that looks broken, "" when all look healthy."""
    t = obs.t
    word_v, since = fault_detection.track_words(s.word_v, s.word_since_s, obs.v, t,
                                                params.adc_lsb_v)
    lagging = roles.motorized and fault_detection.servo_lagging(
        s.last_tilt_cmd_rad, obs.tilt, params.tilt_tolerance_rad)
    s = _replace(s, word_v=word_v, word_since_s=since,
                 servo_lag_since_s=_timer(s.servo_lag_since_s, lagging, t))
    stuck = fault_detection.stuck_photodiodes(
        since, t, obs.v, params.stuck_window_s - 1.5 * obs.dt, params.adc_lsb_v,
        params.noise_rms_v, params.saturation_v)
    if stuck.any():
        return s, f"stuck reading on photodiode {int(np.flatnonzero(stuck)[0])}"
    if roles.array and _array_ready(params, roles, obs):
        levels = s.filtered_v[list(roles.array)] - s.background_v
        if fault_detection.inconsistent_array(levels, params.noise_floor_v(),
                                              params.inconsistency_ratio):
            dark = roles.array[int(np.argmin(levels))]
            return s, f"inconsistent array: photodiode {dark} dark"
    if _held(s.servo_lag_since_s, t, params.servo_fault_s):
        return s, "servo not following its command"
    return s, ""


def _step_hold(rig, params, roles, s, obs, reason: str):
    t = obs.t
    if reason and t - s.phase_t0_s >= params.sensor_fault_timeout_s:
        s = _enter(s, "aborted", t, abort_reason=reason)
    elif not reason:
        s = (_search_again(params, roles, s, t) if s.retries < params.search_retries
             else _enter(s, "aborted", t, abort_reason=s.holds[-1][1] + ", no retry left"))
        return s, _command(params, s, obs)
    return s, _command(params, s, obs, yaw_rate=0.0, tilt=s.last_tilt_cmd_rad)


_STEPS = {"yaw_sweep": _step_yaw_sweep, "face_max": _step_face_max,
          "tilt_sweep": _step_tilt_sweep, "advance": _step_advance, "arpd": _step_arpd,
          "descend": _step_descend, "landed": _step_landed, "lost": _step_lost,
          "aborted": _step_aborted}
assert set(_STEPS) | {"hold"} == set(PHASES)


def guidance_step(rig: Rig, params: GuidanceParams, state: GuidanceState,
                  readings_v: np.ndarray, tilt_measured_rad: float, estimate: Estimate,
                  t: float, dt: float) -> tuple[GuidanceState, Command]:
    """One update of the law: (new state, command). Does not modify its arguments.

    readings_v: (N,) V, one per rig mount, as the OPT101 + ADC output them (dark
    offset, noise and quantisation included). tilt_measured_rad: servo tilt. t, dt: s.
    """
    readings = np.asarray(readings_v, float).reshape(-1)
    if readings.size != len(rig.mounts):
        raise ValueError(f"rig '{rig.name}' has {len(rig.mounts)} photodiodes, got "
                         f"{readings.size} readings")
    if not dt > 0:
        raise ValueError(f"dt must be > 0 s, got {dt}")
    obs = _Obs(readings, float(tilt_measured_rad), estimate, float(t), float(dt))
    s = _observe(state, params, obs)
    roles = _roles(rig)
    if s.phase in TERMINAL_PHASES:
        return _STEPS[s.phase](rig, params, roles, s, obs)
    s, reason = _sensor_fault(rig, params, roles, s, obs)
    if s.phase == "hold":
        s, command = _step_hold(rig, params, roles, s, obs, reason)
    elif reason:
        if not math.isfinite(s.last_tilt_cmd_rad):
            s = _replace(s, last_tilt_cmd_rad=obs.tilt)
        s = _enter(s, "hold", obs.t, holds=s.holds + ((obs.t, reason),))
        command = _command(params, s, obs, yaw_rate=0.0, tilt=s.last_tilt_cmd_rad)
    else:
        s, command = _STEPS[s.phase](rig, params, roles, s, obs)
    return _replace(s, last_tilt_cmd_rad=command.tilt_rad), command
