"""Photodiode guidance laws as pure functions: ArPD-N, SPD, MPD and AIRA.

The law is a state machine. ``guidance_step`` takes the previous GuidanceState, the
photodiode (PD) readings, the measured servo tilt and the drone's own estimate of
itself, and returns a new state and a Command; it never changes its inputs, so a
Drake LeafSystem can keep the state in an abstract discrete state and call it at a
fixed rate (systems/guidance/guidance.py). What it flies with is fixed when the law is
set up: the rig's roles (aira_drake.guidance.roles.rig_roles) and the constants of a
reading (aira_drake.sensing.reading_constants); its tuning (GuidanceParams,
aira_drake.guidance.params) may change per run.

This module dispatches a step to its phase; each phase lives in its own module:
yaw_search (yaw_sweep, face_max), tilt_sweep, advance, descent (arpd, descend, landed)
and recovery (lost, hold, aborted, retries). The state and its phase bookkeeping are in
aira_drake.guidance.state, the default commands in aira_drake.guidance.commands. What
the law reads off the PDs (sweep fits, window slopes, the tilt rate law, the ArPD
vector and gradient) are pure functions in aira_drake.guidance.light_estimates.

Frames: body B (x forward, y left, z up, origin at the CoM); heading frame H
(yaw-aligned, z up). The PD positions are used in H as if B were level (roll and
pitch stay within a few degrees at these speeds). Velocities in a Command are in H.

Phases (aira_drake.guidance.state.PHASES), in the order AIRA runs them (paper,
"Proposed Motorized PD Approach"):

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

ArPD-N starts in ``arpd``; the others start in ``yaw_sweep``. Retries and their count
are explained in aira_drake/guidance/recovery.py.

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
``yaw_search.single_pd_leg`` and the end of the tilt sweep) and then descend blind; in
an ideal drift-free simulation they may still land close, which says nothing about
hardware.
"""

import numpy as np

from aira_drake.guidance import advance, descent, recovery, tilt_sweep, yaw_search
from aira_drake.guidance.commands import Command
from aira_drake.guidance.law_interface import GuidanceReport
from aira_drake.guidance.params import GuidanceParams
from aira_drake.guidance.roles import RigRoles
from aira_drake.guidance.state import (PHASES, TERMINAL_PHASES, Estimate, GuidanceState,
                                       Observation, observed, replaced)
from aira_drake.sensing.reading_constants import ReadingConstants

# The step of each phase but hold (which also needs the fault detectors' verdict):
# (params, roles, reading, state, observation) -> (state, command).
_STEPS = {"yaw_sweep": yaw_search.step_yaw_sweep, "face_max": yaw_search.step_face_max,
          "tilt_sweep": tilt_sweep.step_tilt_sweep, "advance": advance.step_advance,
          "arpd": descent.step_arpd, "descend": descent.step_descend,
          "landed": descent.step_landed, "lost": recovery.step_lost,
          "aborted": recovery.step_aborted}
assert set(_STEPS) | {"hold"} == set(PHASES)


def initial_guidance_state(params: GuidanceParams, roles: RigRoles,
                           reading: ReadingConstants) -> GuidanceState:
    """The state before the first step: ArPD-N starts centring, the others sweeping."""
    if params.yaw_search.sweep_bins < 3:
        raise ValueError(f"sweep_bins must be >= 3, got {params.yaw_search.sweep_bins}")
    return GuidanceState(phase="arpd" if roles.law == "arpd" else "yaw_sweep",
                         tilt_cmd_rad=params.yaw_search.sweep_tilt_rad,
                         background_v=reading.dark_v)


def guidance_step(params: GuidanceParams, roles: RigRoles, reading: ReadingConstants,
                  state: GuidanceState, readings_v: np.ndarray, tilt_measured_rad: float,
                  estimate: Estimate, t: float, dt: float) -> tuple[GuidanceState, Command]:
    """One update of the law: (new state, command). Does not modify its arguments.

    readings_v: (N,) V, one per rig mount, as the OPT101 + ADC output them (dark
    offset, noise and quantisation included). tilt_measured_rad: servo tilt. t, dt: s.
    """
    readings = np.asarray(readings_v, float).reshape(-1)
    if readings.size != len(roles.rig.mounts):
        raise ValueError(f"rig '{roles.rig.name}' has {len(roles.rig.mounts)} photodiodes, "
                         f"got {readings.size} readings")
    if not dt > 0:
        raise ValueError(f"dt must be > 0 s, got {dt}")
    obs = Observation(readings, float(tilt_measured_rad), estimate, float(t), float(dt))
    s = observed(state, params, obs)
    if s.phase in TERMINAL_PHASES:
        return _STEPS[s.phase](params, roles, reading, s, obs)
    s, reason = recovery.sensor_fault(params, roles, reading, s, obs)
    if s.phase == "hold":
        s, command = recovery.step_hold(params, roles, s, obs, reason)
    elif reason:
        s, command = recovery.start_hold(params, s, obs, reason)
    else:
        s, command = _STEPS[s.phase](params, roles, reading, s, obs)
    return replaced(s, last_tilt_cmd_rad=command.tilt_rad), command


def guidance_report(state: GuidanceState) -> GuidanceReport:
    """What the law did besides flying: line-of-sight jumps, retries, holds, abort."""
    return GuidanceReport(los_jumps_s=tuple(state.los_jumps),
                          retries_s=tuple(state.retry_times), holds=tuple(state.holds),
                          abort_reason=state.abort_reason)
