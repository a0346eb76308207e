"""Tuning of the photodiode guidance laws, grouped by the phase that reads it.

A scenario sets these under ``guidance:``, one mapping per group, e.g.
``guidance: {advance: {switch_ratio: 0.9}, recovery: {search_retries: 2}}``. The
sensor's own constants (dark output, noise, ADC step, saturation) are not tuning: the
law gets them from the scenario's photodiode and ADC
(aira_drake.sensing.reading_constants).
"""

import dataclasses
import math

from aira_drake.sensing.reading_constants import ReadingConstants


@dataclasses.dataclass
class HoldParams:
    """Holding the heading, the altitude and the servo tilt, and when each is reached."""

    yaw_rate_max_rad_s: float = 1.5  # rad/s, heading changes outside the sweep
    yaw_gain_1_s: float = 3.0  # 1/s, heading hold: yaw rate = gain * heading error
    altitude_gain_1_s: float = 1.5  # 1/s, altitude hold: vz = gain * altitude error
    vertical_speed_max_m_s: float = 0.4  # m/s, clip of the altitude-hold vz
    tilt_tolerance_rad: float = math.radians(3.0)  # rad, servo "arrived"
    heading_tolerance_rad: float = math.radians(3.0)  # rad, heading "arrived"
    # s, give up turning (keep going with the heading reached): facing the light after
    # a yaw sweep, or turning away from it and back in a daylight tilt sweep.
    turn_timeout_s: float = 5.0


@dataclasses.dataclass
class YawSearchParams:
    """yaw_sweep and face_max: the light's azimuth from a PD turned through 360 deg."""

    # rad/s, 4 s per turn: 100 samples per sweep at the 25 Hz guidance rate.
    sweep_rate_rad_s: float = 0.5 * math.pi
    sweep_bins: int = 36  # yaw bins (10 deg) equalising the weight of each azimuth
    sweep_tilt_rad: float = 0.0  # rad, servo during yaw sweeps: side-facing, longest range
    # A faint light (far away, or only walls lit around a corner) gives a yaw sweep whose
    # fitted direction is uncertain (light_estimates.sweep_direction_error_rad): keep
    # turning, up to max_turns, until the standard error is within this. 3 deg:
    # a 2-sigma heading error then drifts 0.4 m sideways in ~4 m.
    direction_tolerance_rad: float = math.radians(3.0)
    max_turns: int = 3  # each turn costs 4 s; 3 turns cut the error by sqrt(3)
    # rad: the heading comes from the lobe around the sweep's peak (light_estimates.
    # fit_yaw_lobe, blind to lit surfaces behind the drone, which pull the whole turn's
    # fit 4-10 deg off beyond an opening) when the whole turn differs from it by more
    # than the lobe's standard error and that error is within this, i.e. as precise as
    # a sweep is asked to be; from the whole turn otherwise (faint light, where noise,
    # not bias, limits the heading; yaw_search._sweep_heading).
    lobe_max_error_rad: float = math.radians(3.0)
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


@dataclasses.dataclass
class TiltSweepParams:
    """tilt_sweep: the motorized PD swept 0 -> 90 deg to the tilt of the maximum."""

    # rad/s, 45 deg/s: 2 s per tilt sweep, one sample per 1.8 deg at 25 Hz; far below
    # an SG90's ~10 rad/s so the servo follows the ramp. Also the clip of the tilt
    # rate while advancing.
    sweep_rate_rad_s: float = math.radians(45.0)
    # rad, after a yaw sweep without contrast, light counts as "under the drone" only at
    # tilts above this: at 60 deg off the horizon a side-facing PD still reads half.
    overhead_min_tilt_rad: float = math.radians(60.0)


@dataclasses.dataclass
class AdvanceParams:
    """advance: the single-PD phase of AIRA and MPD, towards the light at constant
    altitude, the tilt raised with the intensity."""

    # m/s, advance speed: indoors, small drones fly 0.5-1 m/s; slow enough that the
    # velocity loop (~0.3 s) overshoots by < 0.2 m when the law stops.
    cruise_speed_m_s: float = 0.5
    # Paper, "Reorienting Towards Landing Station": while advancing, a jump of the
    # intensity above its polynomial trend means the drone has come into line of sight
    # of the bulb (an opening reached): stop and sweep yaw and tilt again.
    # (aira_drake.guidance.trend_break holds the detector and its tuning.)
    detect_los_jump: bool = True
    detect_los_jump_below: bool = True  # ...also on each downward PD (AIRA)
    # m, the distance kept from the line on which a shadow's edge lies. At a jump the
    # drone has just crossed the shadow of an edge it cannot see (a wall's end, a door
    # jamb), and the edge lies on the line from there to the light: a straight advance
    # towards the light from near that line grazes it. Before such an advance the
    # drone first steps sideways, into the lit side, until it is this far from the
    # line (advance.edge_sidestep). 0.3 m: the drone's half-width (0.055 m), the
    # heading error of a sweep over the few metres to the edge (3 deg x 2 m = 0.1 m)
    # and the drift of the estimate over the ~10 s of sweeps and legs since the jump
    # (~2 cm/s x 10 s = 0.1 m, Disturbances.velocity_drift_m_s_sqrt_s), rounded up.
    edge_clearance_m: float = 0.3
    sidestep_speed_m_s: float = 0.3  # m/s, the sideways step's speed (the centring cap)
    # After a jump the drone is among the edges of an opening and the walls beyond it,
    # and there a sweep's heading is least sure: lit walls beside the light's direction
    # bias even the lobe fit by 2-4 deg (env4, env5 after their jumps), and the drifting
    # velocity estimate crabs the path by 2-3 deg more (2 cm/s at 0.5 m/s after ~30 s).
    # So each advance after a jump flies this fraction of the range the tilt sweep
    # implies (r = h / tan(tilt)) and measures again: the sideways error of one leg
    # stays within ~0.15 m at 2 m, and each new sweep re-aims at the light instead of
    # letting the error grow. Never shorter than the height above the light: within
    # r = h the array takes over (switch_min_tilt_rad).
    after_jump_leg_fraction: float = 0.5
    # E ~ 1/d^n along the approach: 2 for a PD aimed at a point source whose intensity
    # does not change over the approach (the hint d(tilt)/dt = tan(tilt)/n d(lnE)/dt).
    irradiance_distance_exponent: float = 2.0
    # Rig aira3d (rigs.Rig.descend_on_approach), the paper's future work "descending
    # while travelling": once the bulb is in sight below (the downward PDs above the
    # noise floor) and the motorized PD is aimed at least glide_min_tilt_rad down, the
    # advance descends at glide_fraction of the line of sight's slope, tan(tilt), never
    # faster than the final descent, and levels off at glide_floor_m. Below 1 the path
    # stays above the line of sight (h ~ r^fraction), so it reaches the floor height
    # before it reaches the pad. The floor is where the array leg starts: 0.9 m, within
    # the 0.8-1.2 m the paper's array legs flew from. Lower, its 1 % equality tolerance
    # is a smaller offset than the drift holds still, and the descent commits at the
    # PDs' saturation (~0.45 m) before it has centred: a 0.6 m floor left 3 of 36 LOS
    # starts off the pad (docs/guidance.md, "aira3d").
    glide_fraction: float = 0.8
    glide_min_tilt_rad: float = math.radians(15.0)
    glide_floor_m: float = 0.9
    # s, least-squares window for d(ln E)/dt: 25 samples at 25 Hz; the slope's noise
    # falls as window^-1.5 while the lag grows only as window/2.
    slope_window_s: float = 1.0
    min_track_tilt_rad: float = math.radians(3.0)  # rad, tan(0) = 0 would freeze the tilt
    # 1/s, AIRA: pull of the tilt towards the best tilt implied by the ratio of the
    # downward PDs to the motorized one (best_tilt_from_ratio); 1/s corrects a tilt error
    # in ~1 s, slower than the 25 Hz noise, faster than the ~3 deg/s the best tilt moves.
    tilt_correction_gain_1_s: float = 1.0
    # V above dark at which the downward PDs' ratio gets half weight: 24 LSB, where one
    # reading's error (ReadingConstants.reading_noise_v: 51 uV at 250 SPS, the noise and
    # the rounding) is 1.7 % and the ~5-sample EMA's under 1 %, so the ratio is good to
    # about a percent; below it the weight falls as the level squared. (Chosen when a
    # reading was taken to carry 300 uV, 10 % at 3 mV; kept: it weights by the ratio's
    # accuracy, which the smaller noise only improves.)
    ratio_half_weight_v: float = 3e-3
    stall_drop_fraction: float = 0.1  # the window mean fell 10 % below its peak...
    stall_sigma: float = 4.0  # ...and by more than this many standard errors of the mean
    stall_time_s: float = 0.5  # s, for this long: stop and sweep again
    max_duration_s: float = 30.0  # s, re-sweep at least this often (heading drift)
    # Switch to the array when mean(downward) >= switch_ratio * motorized. For a point
    # source and cosine PDs an aimed PD reads d/h times a downward one at the same
    # place, so the paper's literal "exceeds" (ratio 1) only happens overhead in an
    # ideal field; the downward PDs also sit 6 cm behind the motorized one (~10 % less
    # light at r ~ h/2). 0.8 switches at a ground distance of ~0.5 h, inside the ArPD3
    # range (h: height above the light).
    switch_ratio: float = 0.8
    switch_hold_s: float = 0.2  # s, the switch condition must hold this long
    # rad, ...and the motorized PD must be aimed at least this steeply down: tracking a
    # light at ground distance r from height h it points atan(h / r) below the horizon,
    # 63 deg at the switch's r ~ h / 2, and 45 deg means r = h, the edge of the array's
    # reach. Below it the downward PDs see light the motorized PD is not aimed at.
    switch_min_tilt_rad: float = math.radians(45.0)


@dataclasses.dataclass
class SinglePdParams:
    """The legs of the single-PD baselines (SPD, MPD) between sweeps."""

    step_fraction: float = 0.8  # of the range estimate flown per leg
    max_step_m: float = 2.0  # m, longest leg between sweeps
    stop_radius_m: float = 0.08  # m, range estimate below which it descends
    approach_gain_1_s: float = 1.5  # 1/s, speed = gain * distance left on the leg


@dataclasses.dataclass
class CentringParams:
    """arpd (and the descent's gentle centring): the array of downward PDs."""

    # 1/s, centring gain on the displacement estimate; with a ~0.3 s velocity loop the
    # closed loop is damped (zeta ~ 0.9) and settles in ~4 s.
    gain_1_s: float = 0.8
    speed_max_m_s: float = 0.3  # m/s, clip of the centring speed
    # 1/s, integral of the centring command (k_i / k_p): the flight controller tracks
    # its *estimated* velocity, so a bias b of that estimate (drift) leaves a P-only
    # centring b / gain_1_s off the light (4 cm at 3 cm/s) and the readings never
    # equal. The integral settles at b; gain_1_s / 4 makes r'' + k r' + k_i r = 0
    # critically damped (~5 s to absorb a bias step).
    integral_rate_1_s: float = 0.2
    # m/s, clamp: the drift the integral may have to absorb, 3 sigma on both axes of
    # the velocity estimate's random walk over a 120 s episode (3 * 0.004 m/s/sqrt(s) *
    # sqrt(120 s) * sqrt(2); Disturbances.velocity_drift_m_s_sqrt_s). It was 0.1 m/s,
    # which left a drone whose drift reached 0.135 m/s after 80 s hovering 4 cm off the
    # light, the readings 2.5 % apart, until the episode timed out (env3 with relays,
    # north_west, seed 10). Wind-up is kept off by the hold-still condition below.
    integral_max_m_s: float = 0.19
    # m/s, integrate only while the drone holds still over the light: while the
    # displacement the array reads changes slower than this (conditional anti-windup:
    # not during the approach, where it would wind up and overshoot). It used to be a
    # bound on the P command itself, which a bias above it (0.1 m/s after 60-100 s of
    # drift; Disturbances.velocity_drift_m_s_sqrt_s) kept the integral from ever
    # absorbing: the drone hovered 13 cm off the light with the readings never equal
    # (docs/sweeps.md, the hall's timeouts). 6 cm/s: a fifth of the approach's speed
    # cap, and ~5x the apparent speed that the readings' noise gives at 1 m.
    integral_still_below_m_s: float = 0.06
    # (m + 3) for an order-m Lambertian source seen by downward PDs: grad ln E =
    # -(m + 3) r / d^2; the bulb is close to m = 1.
    log_gradient_factor: float = 4.0
    # Relative spread (max - min) / mean of the array readings counted as "equal":
    # ~0.24 r/h^2 for the 4 cm triangle, so 1 % is within ~4 cm at 1 m. A geometric
    # tolerance: at 0.3 V one reading's error (51 uV with the rounding, 250 SPS) is
    # 0.02 %, and one LSB 0.04 %, both far below it (it was 10 x the relative noise
    # while a reading was taken to carry 300 uV).
    equal_tolerance: float = 0.01
    equal_hold_s: float = 0.3  # s, readings equal this long before descending
    # m above the surface, the highest the array climbs when a PD saturates while it
    # centres (step_arpd: clipped readings look equal): the paper's array legs flew
    # from 0.8-1.2 m. Saturated by daylight the array cannot centre at any height, and
    # stops there.
    saturated_climb_max_m: float = 1.2


@dataclasses.dataclass
class DescentParams:
    """descend and landed."""

    # m/s, final descent: ~4 s from 1 m, within the paper's 7 s final legs.
    speed_m_s: float = 0.25
    centring_fraction: float = 0.5  # of CentringParams.gain_1_s while descending ("gently")
    exit_factor: float = 3.0  # spread > factor * equal_tolerance: stop descending
    # m, below this (or when any PD saturates, below ~0.3 m) the descent is committed.
    commit_altitude_m: float = 0.35
    landed_altitude_m: float = 0.05  # m, CoM above the surface: skids about to touch


@dataclasses.dataclass
class RecoveryParams:
    """lost, retries, hold and aborted: no light, or a sensor that looks broken."""

    lost_after_s: float = 2.0  # s, nothing above the noise floor this long
    search_retries: int = 3  # searches after the first (PX4 PLD_MAX_SRCH: 3)
    # s, a reading unchanged to the LSB this long, while the other PDs show the light
    # changing, is stuck (25 samples at 25 Hz; fault_detection.stuck_photodiodes). The
    # corrected noise (37 uV rms at 250 SPS, below the 125 uV LSB) does not make a live
    # reading change by itself, so the window only sets how soon a fault is seen.
    stuck_window_s: float = 1.0
    # A change of the readings counts as the light's when it exceeds one LSB plus this
    # many noise rms per reading (fault_detection.unexplained_change_v): 4 sigma.
    stuck_noise_sigmas: float = 4.0
    # The others' smallest relative change must move the frozen PD's level by this many
    # times that bound: PDs a few cm apart see relative changes differing by tens of
    # percent, so 2 leaves a live PD certain to change its code.
    stuck_change_factor: float = 2.0
    # One downward PD at the noise floor while another reads this many floors: the
    # array is inconsistent (fault_detection.inconsistent_array).
    inconsistency_ratio: float = 30.0
    # s, servo away from its command this long: it is not following. An SG90 covers
    # 90 deg in 0.15 s; the tilt sweep's 45 deg/s ramp lags by ~1 deg.
    servo_fault_s: float = 1.0
    # s, hold at most this long for a sensor to look healthy again, then abort (PX4
    # PLD_BTOUT, the landing-target timeout, is 5 s).
    sensor_fault_timeout_s: float = 5.0


@dataclasses.dataclass
class GuidanceParams:
    """Tuning of the laws, for a palm-sized drone flying at about 1 m."""

    noise_floor_lsb: float = 3.0  # LSB: a signal must exceed this many LSB to count
    # s, EMA of the readings for the array laws: averages ~5 samples at 25 Hz while
    # lagging the motion by only ~2 cm at 0.3 m/s.
    reading_filter_tau_s: float = 0.1
    # m, the light below the surface the altimeter sees (scene: bulb 5 cm under the
    # pad's top face): heights above the light for the range estimates and centring.
    source_depth_m: float = 0.05
    hold: HoldParams = dataclasses.field(default_factory=HoldParams)
    yaw_search: YawSearchParams = dataclasses.field(default_factory=YawSearchParams)
    tilt_sweep: TiltSweepParams = dataclasses.field(default_factory=TiltSweepParams)
    advance: AdvanceParams = dataclasses.field(default_factory=AdvanceParams)
    single_pd: SinglePdParams = dataclasses.field(default_factory=SinglePdParams)
    centring: CentringParams = dataclasses.field(default_factory=CentringParams)
    descent: DescentParams = dataclasses.field(default_factory=DescentParams)
    recovery: RecoveryParams = dataclasses.field(default_factory=RecoveryParams)

    def noise_floor_v(self, reading: ReadingConstants) -> float:
        """V above dark (or contrast) below which a reading counts as noise."""
        return self.noise_floor_lsb * reading.lsb_v
