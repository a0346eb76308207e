"""Guidance laws in a small kinematic harness with an analytic light field (no Drake)."""

import copy
import dataclasses
import math

import numpy as np
import pytest

from aira_drake.frames import wrap_angle
from aira_drake.guidance import photodiode_law, relay, rigs
from aira_drake.guidance.apriltag_law import APRILTAG_PHASES
from aira_drake.guidance.commands import Command
from aira_drake.guidance.descent import arpd_velocity_H
from aira_drake.guidance.law_interface import GuidanceReport, law_phase_names
from aira_drake.guidance.light_estimates import (arpd_direction_H, fit_yaw_lobe,
                                                 fit_yaw_sweep)
from aira_drake.guidance.params import AdvanceParams, GuidanceParams
from aira_drake.guidance.roles import rig_roles
from aira_drake.guidance.advance import _advance_transition, edge_sidestep
from aira_drake.guidance.tilt_sweep import _after_tilt_sweep
from aira_drake.guidance.yaw_search import _sweep_heading
from aira_drake.guidance.state import PHASES, Estimate, Observation, entered, replaced
from aira_drake.sensing.photodiode import AdcParams, Opt101Params, reading_noise_rms_v
from aira_drake.sensing.reading_constants import (SATURATION_MARGIN_V, ReadingConstants,
                                                  reading_constants)

# --- The analytic light field ------------------------------------------------------
SOURCE_W = np.array([0.0, 0.0, 0.05])  # m, bulb 5 cm above the floor (scene default)
PAD_Z_M = 0.10  # m, top of the glass pad (scene default)
PAD_HALF_M = (0.10, 0.125)  # m, half of the 20 x 25 cm pad
K_ISO = 0.2  # isotropic part of the intensity, relative to the on-axis Lambertian part
DARK_V = 7.5e-3  # V, OPT101 dark output (datasheet)
# V rms, one reading's noise before rounding: the OPT101's dark noise (300 uV over its
# 0.1 Hz - 20 kHz band, datasheet) averaged over the ADC's 4 ms conversion at 250 SPS,
# and the ADC's own (photodiode.reading_noise_rms_v: 37 uV, below the LSB). The harness
# took the 300 uV before; its readings are what the law now gets from the Diagram.
NOISE_V = float(reading_noise_rms_v(0.0, Opt101Params(), AdcParams()))
LSB_V = 125e-6  # V, ADC step
SAT_V = 3.7  # V, OPT101 output swing at 5 V
# What the law assumes of the readings: the harness's own sensor.
READING = ReadingConstants(dark_v=DARK_V, noise_rms_v=NOISE_V, lsb_v=LSB_V,
                           saturation_v=SAT_V - SATURATION_MARGIN_V)
V_PER_W_M2 = 0.6 * 5.2e-6 * 1e6  # 0.6 A/W * 5.2 mm^2 * 1 MOhm
# W/sr: a downward PD 1 m above the bulb reads 0.3 V: dark + V_PER_W_M2 * I0 (1 + K_ISO).
I0_W_SR = (0.3 - DARK_V) / V_PER_W_M2 / (1.0 + K_ISO)

# --- The kinematic drone -----------------------------------------------------------
VELOCITY_TAU_S = 0.3  # s, first-order response of the velocity loop of a small drone
SERVO_RATE_RAD_S = 5.0  # rad/s, below an SG90's ~10 rad/s no-load speed
SKID_M = 0.02  # m, CoM above the skids
DT_S = 0.04  # s, 25 Hz guidance (the scenario default)


def irradiance_W_m2(p_W, n_W, power_scale=1.0):
    """E = I(theta) max(cos psi, 0) / d^2 for the bulb at SOURCE_W, axis +z."""
    d_vec = SOURCE_W - p_W
    d = np.linalg.norm(d_vec, axis=1)
    cos_psi = np.maximum(np.sum(n_W * d_vec, axis=1) / d, 0.0)
    cos_theta = (p_W[:, 2] - SOURCE_W[2]) / d
    intensity = power_scale * I0_W_SR * (np.maximum(cos_theta, 0.0) + K_ISO)
    return intensity * cos_psi / d**2


def rz(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def readings_v(rig, p_WB, yaw, tilt, rng, power_scale=1.0, ambient_v=0.0):
    """OPT101 + ADC outputs; ambient_v: a DC offset on every PD (room light, sun)."""
    p_BP, n_B = rigs.photodiode_frames_B(rig, tilt)
    R = rz(yaw)
    E = irradiance_W_m2(p_WB + p_BP @ R.T, n_B @ R.T, power_scale)
    v = DARK_V + ambient_v + V_PER_W_M2 * E + rng.normal(0.0, NOISE_V, E.shape)
    return np.clip(np.round(v / LSB_V) * LSB_V, 0.0, SAT_V)


def support_z(p_WB):
    on_pad = abs(p_WB[0]) <= PAD_HALF_M[0] and abs(p_WB[1]) <= PAD_HALF_M[1]
    return PAD_Z_M if on_pad else 0.0


@dataclasses.dataclass
class Flight:
    outcome: str  # "landed" (touched down anywhere), "lost", "timeout"
    t_end_s: float
    p_end_W: np.ndarray
    phases: list  # phase names in order of entry
    trajectory: np.ndarray  # (T, 5) x, y, z, yaw, tilt after each step
    step_phases: list  # phase after each step
    report: GuidanceReport = GuidanceReport()  # line-of-sight jumps, retries, holds

    @property
    def landing_error_m(self):
        return float(np.hypot(self.p_end_W[0], self.p_end_W[1]))


def fly(rig_name, start_W, yaw0, seed, power_scale=1.0, t_max_s=120.0, params=None,
        ambient_v=0.0, velocity_bias_W=(0.0, 0.0)):
    """velocity_bias_W: (2,) m/s, the bias of the drone's horizontal velocity estimate
    (its velocity loop tracks the estimate, so it moves at the command less the bias)."""
    rig = rigs.make_rig(rig_name)
    roles = rig_roles(rig)  # once, where the law is set up
    params = params or GuidanceParams()
    rng = np.random.default_rng(seed)
    p = np.array(start_W, float)
    v = np.zeros(3)
    bias = np.array([velocity_bias_W[0], velocity_bias_W[1], 0.0])
    yaw, tilt = float(yaw0), 0.0
    state = photodiode_law.initial_guidance_state(params, roles, READING)
    alpha = 1.0 - math.exp(-DT_S / VELOCITY_TAU_S)
    traj, step_phases, outcome = [], [], "timeout"
    for k in range(int(t_max_s / DT_S)):
        t = k * DT_S
        estimate = Estimate(altitude_m=p[2] - support_z(p), yaw_rad=wrap_angle(yaw),
                            v_H=rz(yaw).T @ (v + bias))
        state, cmd = photodiode_law.guidance_step(
            params, roles, READING, state,
            readings_v(rig, p, yaw, tilt, rng, power_scale, ambient_v), tilt, estimate, t,
            DT_S)
        if state.phase == "lost":  # the episode ends; the drone hovers where it is
            outcome = "lost"
            traj.append([p[0], p[1], p[2], yaw, tilt])
            step_phases.append(state.phase)
            break
        v = v + alpha * (rz(yaw) @ cmd.v_H - bias - v)
        p = p + v * DT_S
        yaw += cmd.yaw_rate_rad_s * DT_S
        tilt += float(np.clip(cmd.tilt_rad - tilt, -SERVO_RATE_RAD_S * DT_S,
                              SERVO_RATE_RAD_S * DT_S))
        traj.append([p[0], p[1], p[2], yaw, tilt])
        step_phases.append(state.phase)
        if p[2] - SKID_M <= support_z(p):
            outcome = "landed"
            break
    return Flight(outcome, t, p, [name for name, _ in state.history], np.array(traj),
                  step_phases, photodiode_law.guidance_report(state))


def first_index(phases, name):
    return phases.index(name) if name in phases else None


def start_point(rng, distance_m):
    """A start at `distance_m` ground distance in a random direction, 1.0-1.2 m high."""
    az = rng.uniform(-math.pi, math.pi)
    return [distance_m * math.cos(az), distance_m * math.sin(az), rng.uniform(1.0, 1.2)]


# --- The ArPD vector and the centring law ------------------------------------------


def test_arpd_direction_points_to_the_source_from_every_side():
    rng = np.random.default_rng(7)
    for name, tilt in (("arpd3", 0.0), ("arpd6", 0.0), ("aira", math.pi / 2)):
        rig = rigs.make_rig(name)
        for az in np.linspace(0.0, 2 * math.pi, 8, endpoint=False):
            for r in (0.2, 0.6):
                yaw = rng.uniform(-math.pi, math.pi)
                p = np.array([r * math.cos(az), r * math.sin(az), 1.1])
                direction_H = arpd_direction_H(rig, readings_v(rig, p, yaw, tilt, rng),
                                               DARK_V)
                direction_W = rz(yaw) @ direction_H
                error = wrap_angle(math.atan2(direction_W[1], direction_W[0])
                                   - (az + math.pi))
                assert abs(error) < math.radians(5.0), (name, az, r)
                assert direction_H[2] == 0.0


def test_arpd_velocity_is_proportional_then_capped():
    rig, params = rigs.make_rig("arpd6"), GuidanceParams()
    floor = params.noise_floor_v(READING)
    p = np.array([m.p_BP[:2] for m in rig.mounts])
    level = 0.3
    # A field with grad ln E = -4 r/h^2, the drone 5 cm to -x of the light at h = 1 m:
    # the displacement estimate is 5 cm towards +x and v = gain * 5 cm.
    h = 1.0 - params.source_depth_m
    g_rel = np.array([4 * 0.05 / (h + params.source_depth_m) ** 2, 0.0])
    levels = level * (1 + p @ g_rel)  # V above dark
    velocity = arpd_velocity_H(rig, params, levels, h, floor)
    np.testing.assert_allclose(velocity, [params.centring.gain_1_s * 0.05, 0.0], rtol=1e-9,
                               atol=1e-12)
    far = level * (1 + p @ (50 * g_rel))
    assert np.linalg.norm(arpd_velocity_H(rig, params, far, h, floor)) == pytest.approx(
        params.centring.speed_max_m_s)
    assert np.all(arpd_velocity_H(rig, params, np.full(6, level), h, floor) == 0.0)
    # Below the noise floor the array reads nothing: no velocity, however uneven.
    assert np.all(arpd_velocity_H(rig, params, 0.5 * floor * (1 + p @ (50 * g_rel)), h,
                                  floor) == 0.0)


# --- The step function ------------------------------------------------------------------


def test_guidance_step_returns_a_new_state_and_leaves_its_inputs_alone():
    rig, params = rigs.make_rig("aira"), GuidanceParams()
    roles = rig_roles(rig)
    rng = np.random.default_rng(1)
    state = photodiode_law.initial_guidance_state(params, roles, READING)
    p = np.array([2.0, 0.5, 1.1])
    for k in range(200):  # through the yaw sweep and into face_max
        before = copy.deepcopy(state)
        readings = readings_v(rig, p, 0.1 * k, 0.0, rng)
        readings_copy = readings.copy()
        estimate = Estimate(1.1, wrap_angle(0.1 * k), np.zeros(3))
        new, cmd = photodiode_law.guidance_step(params, roles, READING, state, readings,
                                                0.0, estimate, k * DT_S, DT_S)
        assert new is not state
        for field in dataclasses.fields(state):
            a, b = getattr(state, field.name), getattr(before, field.name)
            if isinstance(a, np.ndarray):
                np.testing.assert_array_equal(a, b)
            else:
                assert a == b or (a != a and b != b), field.name  # nan == nan here
        np.testing.assert_array_equal(readings, readings_copy)
        assert cmd.phase in PHASES and cmd.v_H.shape == (3,)
        state = new
    assert "face_max" in [name for name, _ in state.history]
    with pytest.raises(ValueError, match="3 photodiodes"):
        photodiode_law.guidance_step(params, roles, READING, state, np.zeros(2), 0.0,
                                     estimate, 9.0, DT_S)


def test_unknown_law_is_rejected():
    rig = rigs.make_rig("arpd3")
    rig.law = "magic"
    with pytest.raises(ValueError, match="unknown law"):
        rig_roles(rig)
    with pytest.raises(ValueError, match="no photodiode roles"):
        rig_roles(rigs.make_rig("apriltag"))


def test_roles_say_which_photodiode_does_what():
    aira = rig_roles(rigs.make_rig("aira"))
    assert (aira.law, aira.single, aira.down, aira.array, aira.motorized) == (
        "aira", 0, (1, 2), (0, 1, 2), True)
    assert aira.single_az_rad == 0.0  # the motorized PD at the front
    arpd = rig_roles(rigs.make_rig("arpd6"))
    assert (arpd.single, arpd.down, arpd.array) == (None, tuple(range(6)), tuple(range(6)))
    spd = rig_roles(rigs.make_rig("spd"))
    assert (spd.single, spd.down, spd.array, spd.motorized) == (0, (), (), False)
    np.testing.assert_array_equal(aira.frames.normals_B(math.pi / 2),
                                  rigs.photodiode_frames_B(aira.rig, math.pi / 2)[1])


def test_reading_constants_are_derived_from_the_photodiode_and_the_adc():
    # The defaults give the constants the law had typed in before, but the noise: one
    # reading now carries the OPT101's noise averaged over the ADC's 4 ms conversion and
    # the ADC's own (photodiode.reading_noise_rms_v, 37 uV), not the 300 uV the OPT101
    # shows over its whole 0.1 Hz - 20 kHz band.
    defaults = reading_constants(Opt101Params(), AdcParams())
    noise_v = float(reading_noise_rms_v(0.0, Opt101Params(), AdcParams()))
    assert noise_v == pytest.approx(36.6e-6, rel=0.01)
    assert defaults == ReadingConstants(dark_v=7.5e-3, noise_rms_v=noise_v, lsb_v=125e-6,
                                        saturation_v=3.6)
    assert defaults.reading_noise_v == math.sqrt(noise_v**2 + 125e-6**2 / 12.0)
    # A coarser ADC moves what the law counts as noise; a lower supply, saturation.
    coarse = reading_constants(Opt101Params(supply_v=3.3), AdcParams(bits=12))
    assert coarse.lsb_v == 16 * defaults.lsb_v
    assert coarse.saturation_v == pytest.approx(3.3 - 1.3 - SATURATION_MARGIN_V)
    params = GuidanceParams()
    assert params.noise_floor_v(coarse) == 16 * params.noise_floor_v(defaults)


# --- Whole flights in the harness ------------------------------------------------------


@pytest.mark.parametrize("rig_name,distance_m", [("arpd3", 0.5), ("arpd6", 0.8)])
def test_arpd_lands_within_10_cm(rig_name, distance_m):
    rng = np.random.default_rng(11)
    for seed in range(3):
        az = 2 * math.pi * seed / 3 + 0.4
        flight = fly(rig_name, [distance_m * math.cos(az), distance_m * math.sin(az), 1.1],
                     rng.uniform(-math.pi, math.pi), seed, t_max_s=40.0)
        assert flight.outcome == "landed", flight.phases
        assert flight.landing_error_m < 0.10
        assert flight.phases == ["arpd", "descend", "landed"]


@pytest.mark.parametrize("bias_m_s", [0.03, 0.1])
def test_arpd_absorbs_a_drifting_velocity_estimate_and_lands(bias_m_s):
    """With the velocity estimate biased, a proportional centring hovers bias / gain off
    the light (12 cm at 0.1 m/s) with the readings never equal. The integral absorbs
    the bias because it runs whenever the drone holds still over the light, however
    large the P command that holds it there (it used to run only while that command was
    under 6 cm/s, and 0.1 m/s of drift, reached after 60-100 s of flight, timed out)."""
    for seed in range(2):
        az = 1.3 + 2.0 * seed
        bias = bias_m_s * np.array([math.cos(az), math.sin(az)])
        flight = fly("arpd3", [0.2, -0.1, 1.1], 0.3 * seed, seed, t_max_s=40.0,
                     velocity_bias_W=bias)
        assert flight.outcome == "landed", flight.phases
        assert flight.landing_error_m < 0.05


def test_arpd_climbs_out_of_saturation_before_it_trusts_equal_readings():
    """Starting low over the pad, 6 cm off, every PD reads its clip level: equal, so a
    law that trusted them would descend where it is. It climbs until the readings come
    back, centres there, and lands near the centre."""
    start = [0.06, 0.0, PAD_Z_M + 0.15]
    rig = rigs.make_rig("arpd3")
    assert np.all(readings_v(rig, np.array(start), 0.0, 0.0, np.random.default_rng(0))
                  >= READING.saturation_v)
    flight = fly("arpd3", start, 0.0, 0, t_max_s=40.0)
    assert flight.outcome == "landed", flight.phases
    assert flight.trajectory[:, 2].max() > start[2] + 0.1  # it climbed
    assert flight.landing_error_m < 0.03


@pytest.mark.parametrize("distance_m", [1.0, 3.0, 6.0, 10.0])
def test_aira_lands_within_10_cm_in_the_papers_phase_order(distance_m):
    rng = np.random.default_rng(int(distance_m * 10))
    start = start_point(rng, distance_m)
    flight = fly("aira", start, rng.uniform(-math.pi, math.pi), seed=int(distance_m),
                 t_max_s=90.0)
    assert flight.outcome == "landed", flight.phases
    assert flight.landing_error_m < 0.10
    # The NLOS jump detector must not fire in line of sight; nothing to recover from.
    assert flight.report == GuidanceReport()
    order = [first_index(flight.phases, name)
             for name in ("yaw_sweep", "tilt_sweep", "advance", "arpd", "descend", "landed")]
    assert None not in order and order == sorted(order), flight.phases
    # Altitude held until the descent (the altimeter sees the 10 cm pad: +0.1 m there).
    before_descent = flight.step_phases.index("descend")
    assert np.all(np.abs(flight.trajectory[:before_descent, 2] - start[2]) < 0.13)
    # The switch to the array happens near the light (switch_ratio 0.8: r ~ 0.5 h).
    k = flight.step_phases.index("arpd")
    assert 0.2 < np.hypot(*flight.trajectory[k, :2]) < 1.0


def test_aira_tilt_follows_the_best_tilt_during_the_advance():
    flight = fly("aira", [0.0, -6.0, 1.1], 0.3, seed=5)
    steps = [k for k, name in enumerate(flight.step_phases) if name == "advance"]
    x, y, z, _, tilt = flight.trajectory[steps].T
    r = np.hypot(x, y)
    best = np.arctan2(z + rigs.MOUNT_Z_B_M - SOURCE_W[2], r)
    in_range = (r > 0.8) & (r < 3.0)
    assert np.count_nonzero(in_range) > 50
    assert np.max(np.abs(tilt[in_range] - best[in_range])) < math.radians(8.0)


def test_aira_resweeps_after_overshooting_when_it_never_switches():
    # With the switch disabled the drone flies over the light; the falling intensity must
    # stop it and trigger a new sweep instead of flying on.
    params = GuidanceParams(advance=AdvanceParams(switch_ratio=1e9))
    flight = fly("aira", [3.0, 0.0, 1.1], 2.0, seed=2, params=params, t_max_s=30.0)
    first_advance = flight.phases.index("advance")
    assert flight.phases[first_advance + 1] == "yaw_sweep"
    assert flight.trajectory[:, 0].min() > -1.2  # overshoot past the light < 1.2 m


@pytest.mark.parametrize("rig_name", ["spd", "mpd"])
def test_single_pd_baselines_step_in_legs_and_land_roughly(rig_name):
    flight = fly(rig_name, [1.5, 0.0, 1.1], 2.5, seed=4, t_max_s=90.0)
    assert flight.outcome == "landed", flight.phases
    assert flight.phases.count("yaw_sweep") >= 2  # sweep, move, repeat
    assert "arpd" not in flight.phases
    assert flight.landing_error_m < 0.2


def test_aira_ignores_a_dc_offset_on_every_pd():
    # Paper, "Outdoors": ambient IR adds a DC offset that must not matter. Taken as dark
    # light, 50 mV makes the downward PDs look as bright as the motorized one at 3 m.
    flight = fly("aira", [0.0, 3.0, 1.1], -1.0, seed=6, ambient_v=0.05)
    assert flight.outcome == "landed", flight.phases
    assert flight.landing_error_m < 0.10
    k = flight.step_phases.index("arpd")
    assert np.hypot(*flight.trajectory[k, :2]) < 1.0


def test_far_beyond_range_ends_lost_in_place():
    flight = fly("aira", [40.0, 0.0, 1.1], 1.0, seed=3)
    assert flight.outcome == "lost"
    # The first search and RecoveryParams.search_retries more, then lost.
    retries = GuidanceParams().recovery.search_retries
    assert flight.phases == ["yaw_sweep", "tilt_sweep"] * (1 + retries) + ["lost"]
    assert len(flight.report.retries_s) == retries and flight.report.abort_reason == ""
    assert np.hypot(flight.p_end_W[0] - 40.0, flight.p_end_W[1]) < 0.05
    assert flight.p_end_W[2] == pytest.approx(1.1, abs=0.05)


@pytest.mark.parametrize("rig_name", ["aira", "mpd", "spd", "arpd3"])
def test_source_off_ends_lost_without_moving(rig_name):
    # Up to 3 yaw turns per search (no contrast: an uncertain direction) and
    # RecoveryParams.search_retries more searches before lost: about a minute.
    for seed in range(3):
        flight = fly(rig_name, [1.0, 0.5, 1.1], 0.5, seed, power_scale=0.0, t_max_s=90.0)
        assert flight.outcome == "lost", flight.phases
        assert "descend" not in flight.phases and "advance" not in flight.phases
        assert np.hypot(flight.p_end_W[0] - 1.0, flight.p_end_W[1] - 0.5) < 0.05
        assert flight.p_end_W[2] == pytest.approx(1.1, abs=0.05)
    lit_room = fly("aira", [1.0, 0.5, 1.1], 0.5, 0, power_scale=0.0, ambient_v=0.02)
    assert lit_room.outcome == "lost" and "advance" not in lit_room.phases


def test_same_seed_same_flight():
    a = fly("aira", [2.0, 1.0, 1.1], 0.7, seed=9)
    b = fly("aira", [2.0, 1.0, 1.1], 0.7, seed=9)
    c = fly("aira", [2.0, 1.0, 1.1], 0.7, seed=10)
    np.testing.assert_array_equal(a.trajectory, b.trajectory)
    assert a.phases == b.phases
    assert a.trajectory.shape != c.trajectory.shape or not np.array_equal(a.trajectory,
                                                                         c.trajectory)


def _first_sweep_turns(flight):
    """Turns of the first yaw sweep, from the yaw it had when face_max began."""
    k = flight.step_phases.index("face_max")
    return (flight.trajectory[k, 3] - flight.trajectory[0, 3]) / (2.0 * math.pi)


def test_a_faint_light_is_swept_again():
    # With the reading noise at the ADC's data rate (37 uV, 51 uV with the rounding) a
    # 100-sample turn fixes the direction to sigma sqrt(2 / 100) / a: at the detection
    # floor (contrast 2a = 3 LSB) 2.2 deg, inside the default 3 deg, so any light the
    # law can see is now found in one turn (the 9 m of this test needed two while a
    # reading carried 300 uV). 12 m away (contrast ~4.5 LSB) one turn leaves 1.5 deg:
    # a 1 deg tolerance makes the law keep turning and end the advance early to measure
    # again; 2 m away one turn is enough.
    defaults = GuidanceParams()
    tight = dataclasses.replace(defaults, yaw_search=dataclasses.replace(
        defaults.yaw_search, direction_tolerance_rad=math.radians(1.0)))
    once = fly("aira", [12.0, 0.0, 1.1], 0.0, seed=1, t_max_s=40.0)
    faint = fly("aira", [12.0, 0.0, 1.1], 0.0, seed=1, t_max_s=40.0, params=tight)
    bright = fly("aira", [2.0, 0.0, 1.1], 0.0, seed=1, t_max_s=40.0, params=tight)
    assert _first_sweep_turns(once) == pytest.approx(1.0, abs=0.1)
    assert _first_sweep_turns(bright) == pytest.approx(1.0, abs=0.1)
    assert _first_sweep_turns(faint) > 1.9
    # After three turns the error (0.9 deg) allows a leg (yaw_search._heading_leg_m:
    # 0.4 m / tan(2 sigma) = 13 m) longer than the 12 m to the light: the short legs
    # need a direction error above ~2 deg, which the corrected noise gives only within
    # half an LSB of the detection floor, so they are not asserted here.


def test_state_updates_copy_and_reject_unknown_fields():
    rig = rigs.make_rig("aira")
    state = photodiode_law.initial_guidance_state(GuidanceParams(), rig_roles(rig), READING)
    moved = replaced(state, substage=2)
    assert moved.substage == 2 and state.substage == 0 and type(moved) is type(state)
    assert dataclasses.replace(state, substage=2) == moved
    with pytest.raises(TypeError, match="no field"):
        replaced(state, substge=2)


def test_both_laws_name_their_phases_by_rig_law():
    assert law_phase_names(rigs.make_rig("aira").law) == PHASES
    assert law_phase_names(rigs.make_rig("arpd3").law) == PHASES
    assert law_phase_names(rigs.make_rig("apriltag").law) == APRILTAG_PHASES


def test_guidance_tuning_is_set_per_phase_group_from_scenario_yaml(tmp_path):
    from aira_drake.scenario import load_scenario
    from aira_drake.typed_yaml import SceneError

    f = tmp_path / "tuned.yaml"
    f.write_text("guidance: {noise_floor_lsb: 4.0, advance: {switch_ratio: 0.9},\n"
                 "           recovery: {search_retries: 1}}\n")
    tuned = load_scenario(f).guidance
    assert tuned.noise_floor_lsb == 4.0 and tuned.advance.switch_ratio == 0.9
    assert tuned.recovery.search_retries == 1
    assert tuned.advance.cruise_speed_m_s == GuidanceParams().advance.cruise_speed_m_s
    # The flat keys of before, and the sensor's constants, are no tuning any more.
    for old_key in ("switch_ratio: 0.9", "dark_v: 0.0075"):
        f.write_text(f"guidance: {{{old_key}}}\n")
        with pytest.raises(SceneError, match="guidance." + old_key.split(":")[0]):
            load_scenario(f)


# --- Near an opening: the bulb coming into view beside the drone --------------------


def _advance_in_constant_light(levels_v, tilt_rad, t_max_s, seed=0):
    """AIRA advancing at 0.5 m/s in a light the test writes: levels_v(t) gives each PD's
    level above dark. The servo follows its command exactly. Returns (phases entered
    after the advance, the final state)."""
    roles = rig_roles(rigs.make_rig("aira"))
    params = GuidanceParams()
    rng = np.random.default_rng(seed)
    state = photodiode_law.initial_guidance_state(params, roles, READING)
    state = entered(state, "advance", 0.0, tilt_cmd_rad=tilt_rad)
    estimate = Estimate(altitude_m=1.1, yaw_rad=0.0, v_H=np.array([0.5, 0.0, 0.0]))
    for k in range(int(t_max_s / DT_S)):
        t = k * DT_S
        v = DARK_V + levels_v(t) + rng.normal(0.0, NOISE_V, 3)
        v = np.round(v / LSB_V) * LSB_V
        state, _ = photodiode_law.guidance_step(params, roles, READING, state, v,
                                                state.tilt_cmd_rad, estimate, t, DT_S)
        if state.phase != "advance":
            break
    return [name for name, _ in state.history], state


def test_a_jump_on_one_downward_pd_stops_the_advance_for_a_sweep_and_remembers_where():
    """The bulb comes into view of the downward PDs only (the motorized one aimed at a
    lit wall), one PD a few samples after the other: the law stops to sweep (the
    paper's rule) rather than taking the array, although the downward PDs now read
    more than the motorized one, and remembers where and which way it was flying."""
    roles = rig_roles(rigs.make_rig("aira"))
    t_jump = 2.0

    def levels(t):
        v = np.full(3, 5e-3)  # V above dark: the motorized PD on reflected light
        v[list(roles.down)] = 2e-3 if t < t_jump else 6e-3
        v[roles.down[1]] = 2e-3 if t < t_jump + 0.12 else 6e-3  # crosses the edge later
        return v

    phases, state = _advance_in_constant_light(levels, math.radians(60.0), 6.0)
    assert phases[-2:] == ["advance", "yaw_sweep"], phases
    (t_detect,) = state.los_jumps
    assert t_jump < t_detect < t_jump + 0.3
    np.testing.assert_allclose(state.jump_xy_m, [0.5 * t_detect, 0.0], atol=0.03)
    np.testing.assert_allclose(state.jump_motion_xy, [1.0, 0.0])


@pytest.mark.parametrize("offset_m, expected_m", [(0.0, 0.3), (0.1, 0.2), (0.5, 0.0),
                                                  (-0.1, 0.4)])
def test_the_sidestep_keeps_the_clearance_from_the_line_through_the_jump(offset_m,
                                                                         expected_m):
    """Jump at the origin flying east; the light then found to the south-west (a wall's
    end north-east of it casting the shadow). The edge lies on the line from the jump
    towards the light; the lit side is the one the drone was moving into (east's part
    across that line), and the step makes up what the drone lacks of 0.3 m from it."""
    params = GuidanceParams()
    roles = rig_roles(rigs.make_rig("aira"))
    heading = math.radians(-135.0)
    u = np.array([math.cos(heading), math.sin(heading)])
    lit = np.array([1.0, 0.0]) - np.array([1.0, 0.0]) @ u * u
    lit /= np.linalg.norm(lit)
    state = photodiode_law.initial_guidance_state(params, roles, READING)
    state = replaced(state, jump_xy_m=np.zeros(2), jump_motion_xy=np.array([1.0, 0.0]),
                     position_xy_m=0.4 * u + offset_m * lit)
    step_m, direction = edge_sidestep(params, state, heading)
    assert step_m == pytest.approx(expected_m, abs=1e-9)
    if expected_m:
        np.testing.assert_allclose(direction, lit)
    # Head-on, or without a jump, there is no side to step to.
    head_on = replaced(state, jump_motion_xy=u.copy())
    assert edge_sidestep(params, head_on, heading)[0] == 0.0
    fresh = photodiode_law.initial_guidance_state(params, roles, READING)
    assert edge_sidestep(params, fresh, heading)[0] == 0.0


@pytest.mark.parametrize("tilt_deg, next_phase", [(20.0, "yaw_sweep"), (60.0, "arpd")])
def test_the_array_takes_over_only_from_a_motorized_pd_aimed_steeply_down(tilt_deg,
                                                                          next_phase):
    roles = rig_roles(rigs.make_rig("aira"))
    params = GuidanceParams()
    state = photodiode_law.initial_guidance_state(params, roles, READING)
    t = 10.0
    state = entered(state, "advance", 8.0, tilt_cmd_rad=math.radians(tilt_deg),
                    switch_since_s=t - params.advance.switch_hold_s)
    obs = Observation(v=np.full(3, DARK_V), tilt=math.radians(tilt_deg),
                      est=Estimate(altitude_m=1.1, yaw_rad=0.0, v_H=np.zeros(3)), t=t,
                      dt=DT_S)
    nxt = _advance_transition(params, roles, state, obs)
    assert nxt.phase == next_phase


def _yaw_sweep_heading(told_latency_s, age_steps=1, distance_m=3.0, seed=0):
    """The heading (rad) a yaw sweep in place at distance_m from the bulb chooses when
    each reading holds the light of age_steps guidance steps ago (as the Diagram's
    sample-and-filter chain delivers it) and the law is told the latency is
    told_latency_s. The light is at azimuth pi."""
    rig = rigs.make_rig("aira")
    roles = rig_roles(rig)
    params = GuidanceParams()
    reading = dataclasses.replace(READING, latency_s=told_latency_s)
    rng = np.random.default_rng(seed)
    p = np.array([distance_m, 0.0, 1.1])
    state = photodiode_law.initial_guidance_state(params, roles, reading)
    yaws, tilt, yaw = [0.0] * (age_steps + 1), 0.0, 0.0
    for k in range(400):
        v = readings_v(rig, p, yaws[-1 - age_steps], tilt, rng)
        estimate = Estimate(altitude_m=1.1, yaw_rad=wrap_angle(yaw), v_H=np.zeros(3))
        state, cmd = photodiode_law.guidance_step(params, roles, reading, state, v, tilt,
                                                  estimate, k * DT_S, DT_S)
        if state.phase != "yaw_sweep":
            assert state.phase == "face_max"
            return state.yaw_target_rad
        yaw += cmd.yaw_rate_rad_s * DT_S
        yaws.append(yaw)
    raise AssertionError("the sweep did not end")


def test_the_yaw_sweep_pairs_each_reading_with_the_heading_of_its_light():
    """Readings one 40 ms guidance step old (twice the Diagram's 20 ms, so that the
    effect stands above the noise), during a 90 deg/s sweep: a law that pairs them with
    the heading of the step that gets them turns 3.6 deg past the light; told the
    chain's latency (ReadingConstants.latency_s), it pairs them with the heading their
    light arrived at."""
    late = wrap_angle(_yaw_sweep_heading(0.0) - math.pi)
    assert math.degrees(late) == pytest.approx(3.6, abs=0.5)
    told = wrap_angle(_yaw_sweep_heading(DT_S) - math.pi)
    assert abs(math.degrees(told)) < 0.5
    # Fresh readings and no latency: the same as the told case, within the noise.
    fresh = wrap_angle(_yaw_sweep_heading(0.0, age_steps=0) - math.pi)
    assert abs(math.degrees(fresh - told)) < 0.5


@pytest.mark.parametrize("range_m", [4.0, 1.5])
def test_after_a_jump_each_advance_flies_half_the_range_the_tilt_implies(range_m):
    """Before any jump the advance is as long as the heading allows (here unlimited);
    after one, it ends for a new sweep after half the range r = h / tan(tilt), and never
    before the array's reach (r = h)."""
    params = GuidanceParams()
    roles = rig_roles(rigs.make_rig("aira"))
    altitude = 1.1
    h = altitude + params.source_depth_m
    obs = Observation(v=np.full(3, DARK_V), tilt=0.0,
                      est=Estimate(altitude_m=altitude, yaw_rad=0.0, v_H=np.zeros(3)),
                      t=20.0, dt=DT_S)
    state = photodiode_law.initial_guidance_state(params, roles, READING)
    state = entered(state, "tilt_sweep", 18.0, best_tilt_rad=math.atan2(h, range_m),
                    heading_leg_m=math.inf)
    assert _after_tilt_sweep(params, roles, state, obs).leg_goal_m == math.inf
    jumped = replaced(state, jump_xy_m=np.array([1.0, 0.0]),
                      jump_motion_xy=np.array([0.0, 1.0]), position_xy_m=np.array([1.0, 0.0]))
    leg = _after_tilt_sweep(params, roles, jumped, obs)
    assert leg.phase == "advance"
    assert leg.leg_goal_m == pytest.approx(max(0.5 * range_m, h))


def test_the_sweep_takes_the_lobe_only_where_the_whole_turn_is_pulled_off_it():
    """A lit wall behind the drone pulls the whole turn's direction 8 deg off the bulb:
    the heading is the lobe's. A faint lone lobe near the detection floor: the two
    agree within the lobe's noise and the heading is the whole turn's, the less noisy."""
    params = GuidanceParams()
    roles = rig_roles(rigs.make_rig("aira"))
    az = np.linspace(0.0, 2 * math.pi, 100, endpoint=False)
    rng = np.random.default_rng(4)
    bulb = math.radians(-160.0)
    lobe = lambda centre: np.maximum(np.cos(az - centre), 0.0)  # noqa: E731
    cases = {"pulled": DARK_V + 0.02 * lobe(bulb) + 0.006 * lobe(0.0),
             "faint": DARK_V + 4 * NOISE_V * lobe(bulb)}
    for name, clean in cases.items():
        v = clean + rng.normal(0.0, NOISE_V, az.size)
        state = replaced(photodiode_law.initial_guidance_state(params, roles, READING),
                         sweep_x_rad=az, sweep_v=v)
        whole = fit_yaw_sweep(az, v, params.yaw_search.sweep_bins)
        fitted = fit_yaw_lobe(az, v, READING.reading_noise_v, params.yaw_search.sweep_bins)
        heading, _ = _sweep_heading(params, READING, state, whole)
        chosen = fitted.angle_rad if name == "pulled" else whole.angle_rad
        assert wrap_angle(heading - chosen) == pytest.approx(0.0, abs=1e-12), name
        if name == "pulled":
            assert abs(wrap_angle(whole.angle_rad - bulb)) > math.radians(5.0)
            assert abs(wrap_angle(heading - bulb)) < math.radians(0.5)
    assert abs(wrap_angle(fitted.angle_rad - whole.angle_rad)) < fitted.error_rad


def test_a_relay_handover_starts_a_fresh_search_and_keeps_the_record():
    params, roles = GuidanceParams(), rig_roles(rigs.resolve_rig("aira"))
    flown = replaced(
        entered(photodiode_law.initial_guidance_state(params, roles, READING), "descend",
                12.0),
        altitude_ref_m=1.1, filtered_v=np.full(3, 0.4), position_xy_m=np.array([3.0, 1.0]),
        los_jumps=(7.5,), retries=1, retry_times=(4.0,), background_v=0.2)
    fresh = relay.relay_handover(params, roles, READING, flown)
    assert fresh.phase == "yaw_sweep"
    assert fresh.history == flown.history  # the next observation adds the new phase
    np.testing.assert_array_equal(fresh.position_xy_m, [3.0, 1.0])
    assert (fresh.los_jumps, fresh.retries, fresh.retry_times) == ((7.5,), 1, (4.0,))
    # the levels of the last beacon are forgotten; the first step re-reads them
    assert math.isnan(fresh.altitude_ref_m) and fresh.filtered_v.size == 0
    assert fresh.background_v == READING.dark_v


def _relay_hold_v_H(p_WB, yaw, phase="yaw_sweep", rng=None):
    """(3,) m/s: a hovering search command with the hold over a relay at the origin
    (the harness's bulb) added, the AIRA rig at p_WB, heading yaw, servo side-facing."""
    params, roles = GuidanceParams(), rig_roles(rigs.resolve_rig("aira"))
    rng = rng if rng is not None else np.random.default_rng(0)
    hover = Command(v_H=np.zeros(3), yaw_rate_rad_s=0.5, tilt_rad=0.0,
                                   phase=phase)
    v = readings_v(roles.rig, np.asarray(p_WB, float), yaw, 0.0, rng)
    held = relay.held_over_relay(params, roles, READING, hover, v, p_WB[2] - PAD_Z_M)
    assert held.yaw_rate_rad_s == hover.yaw_rate_rad_s and held.tilt_rad == 0.0
    return held.v_H


def test_the_hold_over_a_relay_centres_along_the_downward_pair():
    """AIRA's two downward PDs lie along body y: 10 cm off the relay along it, the hold
    flies back at the centring law's speed; along body x it cannot see the offset."""
    params = GuidanceParams()
    v = _relay_hold_v_H([0.0, 0.10, 1.1], 0.0)
    assert v[1] < -0.5 * params.centring.gain_1_s * 0.10 and abs(v[0]) < 1e-9
    assert v[2] == 0.0
    turned = _relay_hold_v_H([0.10, 0.0, 1.1], 0.5 * math.pi)  # body y is world -x
    assert turned[1] > 0.5 * params.centring.gain_1_s * 0.10  # +y_H: towards world -x
    np.testing.assert_allclose(_relay_hold_v_H([0.10, 0.0, 1.1], 0.0)[:2], 0.0, atol=1e-3)
    for phase in ("advance", "arpd", "descend", "lost"):  # only while searching
        np.testing.assert_array_equal(_relay_hold_v_H([0.0, 0.10, 1.1], 0.0, phase), 0.0)


def test_a_search_held_over_its_relay_does_not_creep_sideways_with_the_drift():
    """The 7.5 s search after a handover (a 4 s yaw turn, then the heading of the next
    beacon held, here world x) with a 5 cm/s velocity-estimate bias: hovering on the
    estimate alone creeps 0.3 m across the next leg's path. Held over the relay, the
    downward pair (along body y, across the path once the heading is held) keeps the
    cross-track offset at the proportional hold's bias / gain; along the path it cannot see, and that offset
    only moves the leg's start along its own line."""
    bias_W = np.array([0.03, 0.04])  # m/s, what the drone moves at when told to hover
    rng = np.random.default_rng(3)
    cross_track = {}
    for hold in (False, True):
        p, yaw = np.array([0.0, 0.0, 1.1]), 0.0
        v_W = np.zeros(2)
        for step in range(int(7.5 / DT_S)):
            yaw_rate = 2.0 * math.pi / 4.0 if step * DT_S < 4.0 else 0.0
            v_cmd_H = (_relay_hold_v_H(p, yaw, rng=rng)[:2] if hold else np.zeros(2))
            target_W = rz(yaw)[:2, :2] @ v_cmd_H + bias_W
            v_W += (target_W - v_W) * DT_S / VELOCITY_TAU_S
            p[:2] += v_W * DT_S
            yaw += yaw_rate * DT_S
        cross_track[hold] = abs(float(p[1]))
    assert cross_track[False] > 0.25
    # a proportional hold settles bias / gain off (5 cm here), not more
    assert cross_track[True] < bias_W[1] / GuidanceParams().centring.gain_1_s + 0.01


def test_the_landed_phase_keeps_the_drift_the_centring_absorbed():
    """At touchdown the horizontal setpoint stays what held the drone still over the
    pad, the centring integral (the velocity estimate's drift), not a step to zero."""
    params, roles = GuidanceParams(), rig_roles(rigs.resolve_rig("aira"))
    landed = replaced(
        entered(photodiode_law.initial_guidance_state(params, roles, READING), "landed",
                30.0),
        altitude_ref_m=1.1, filtered_v=np.full(3, 3.0),
        centring_integral_m_s=np.array([0.03, -0.02]))
    est = Estimate(altitude_m=0.01, yaw_rad=0.0, v_H=np.zeros(3))
    _, cmd = photodiode_law.guidance_step(params, roles, READING, landed, np.full(3, 3.0),
                                          math.pi / 2, est, 30.04, DT_S)
    assert cmd.phase == "landed"
    np.testing.assert_array_equal(cmd.v_H, [0.03, -0.02, -params.descent.speed_m_s])
