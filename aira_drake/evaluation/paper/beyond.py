"""Beyond the paper (issue 15): the paper's DC chain against the lock-in receiver.

Two parts, both for the paper report's "Beyond the paper" section:

- ``detection_range_m``: how far along the ground a side-facing photodiode still
  detects the station's bulb, by direct light alone (a light-only computation like the
  report's light figures, not a flight). The DC chain detects the bulb where its mean
  light above dark reaches max(3 sigma of a reading, one ADC step), and not at all
  where daylight saturates the OPT101; the lock-in where the bulb's reading reaches 3
  sigma of one quadrature's noise (the shot noise of all light, daylight included),
  and not at all where daylight clips its front end.
- ``lockin_budget``: the lock-in receiver's sensing power beside the DC chain's, at the
  same average bulb power (a beacon's radiant_power_w is its average: the drone-side
  budget is all that changes).

The flights side by side are the paper grid's ``beyond`` experiment
(aira_drake.evaluation.paper.experiments).
"""

import dataclasses

import numpy as np

from aira_drake.evaluation import power
from aira_drake.evaluation.paper import metrics as pm
from aira_drake.evaluation.paper.experiments import beyond_labels, dc_counterpart
from aira_drake.evaluation.paper.grids import repo_path
from aira_drake.evaluation.paper.light import FreeField
from aira_drake.evaluation.paper.results_dir import experiment_rows
from aira_drake.light import modulation as modulation_lib
from aira_drake.light.daylight import Daylight
from aira_drake.scenario import (LockIn, Scenario, load_scenario, load_scenario_scene,
                                 uses_lockin)
from aira_drake.scene.schema import SquareWave
from aira_drake.sensing import lockin, photodiode
from aira_drake.sensing.adc import lsb_v
from aira_drake.sensing.receiver import Receiver

# The carrier assumed for a scene whose bulb is steady (the hall): the shipped beacons'.
DEFAULT_CARRIER = SquareWave(frequency_hz=1050.0, duty=0.5)
SNR = 3.0  # detection: the signal at three times the noise rms


@dataclasses.dataclass(frozen=True)
class DetectionRange:
    range_m: float  # m along the ground; 0 where daylight saturates the receiver
    saturated: bool  # daylight alone saturates (DC) or clips (lock-in) the front end
    ambient_w_m2: float  # W/m^2, the effective daylight on the photodiode


def detection_range_m(scene, scenario: Scenario, height_m: float,
                      max_m: float = 200.0) -> DetectionRange:
    """The farthest ground distance at which a side-facing photodiode `height_m` up,
    facing the station from the +x side, detects the scene's bulb (module docstring),
    read by `scenario`'s receiver (DC or lock-in) through its filters. For scenes with
    one emitter, the station's: any other's direct light would count as the bulb's."""
    field = FreeField.from_scene(scene, pd=scenario.photodiode,
                                 receiver=Receiver.for_scenario(scenario, scene))
    center = np.asarray(field.center_xy, float)
    normal = np.array([[-1.0, 0.0, 0.0]])  # facing the station from +x
    ambient = 0.0
    if scene.ambient is not None:
        ambient = float(Daylight.for_scenario(scene.ambient, scenario)
                        .effective_irradiance(normal)[0])

    def point(d):
        return np.array([[center[0] + d, center[1], height_m]])

    if uses_lockin(scenario):
        detects, saturated = _lockin_detector(scenario.receiver, scenario.photodiode,
                                              scene, ambient)
    else:
        detects, saturated = _dc_detector(scenario.photodiode, scenario.adc, ambient)
    if saturated:
        return DetectionRange(0.0, True, ambient)

    def seen(d):
        return detects(float(field.effective_irradiance(point(d), normal)[0]))

    near, far = 0.5, max_m
    if not seen(near):
        return DetectionRange(0.0, False, ambient)
    if seen(far):
        return DetectionRange(far, False, ambient)
    while far - near > 0.01:  # the reading falls monotonically with distance out here
        mid = 0.5 * (near + far)
        near, far = (mid, far) if seen(mid) else (near, mid)
    return DetectionRange(near, False, ambient)


def _dc_detector(pd: photodiode.Opt101Params, adc: photodiode.AdcParams, ambient: float):
    if float(photodiode.mean_output_voltage(ambient, pd)) >= photodiode.saturation_voltage(pd):
        return None, True
    floor = max(SNR * float(photodiode.reading_noise_rms_v(ambient, pd, adc)), lsb_v(adc))

    def detects(e_bulb):
        return float(photodiode.mean_output_voltage(e_bulb, pd)) - pd.dark_output_v >= floor
    return detects, False


def _lockin_detector(params: LockIn, pd: photodiode.Opt101Params, scene, ambient: float):
    front = params.front_end(pd)
    if float(photodiode.mean_output_voltage(ambient, front)) >= lockin.clip_level_v(pd, params):
        return None, True
    modulation = scene.emitters[0].modulation or DEFAULT_CARRIER
    channel = lockin.carriers([modulation])[0]
    gain = lockin.carrier_gain(channel, pd, params)

    def detects(e_bulb):
        noise = float(lockin.quadrature_noise_rms_v(
            params, pd, np.array([ambient + e_bulb]), channel.frequency_hz)[0]) / gain
        signal = float(photodiode.mean_output_voltage(e_bulb, front)) - front.dark_output_v
        return signal >= SNR * noise
    return detects, False


# The lock-in's converter and demodulation: a microcontroller sampling each photodiode
# at 20 kSPS (LockIn.sample_rate_hz) and forming I and Q per carrier, in place of the
# ADS1115. Estimate: an RP2040-class MCU running its ADC and one core at 125 MHz draws
# ~20-25 mA at 3.3 V (Raspberry Pi RP2040 datasheet, "Power consumption": ~ 20 mA
# typical with both cores busy at 125 MHz); 22 mA taken. The demodulation itself is
# 3 photodiodes x 20 kSPS x 2 multiply-adds per carrier, under a tenth of one core.
LOCKIN_MCU = power.PowerDraw(
    "microcontroller ADC + I/Q demodulation (RP2040 class, 20 kSPS x 3)", 22e-3, 3.3,
    "Raspberry Pi RP2040 datasheet, power consumption: ~20 mA typical at 125 MHz with "
    "both cores running; 22 mA taken for ADC + one busy core", "estimate")


def lockin_budget(method: str, n_photodiodes: int, *, servo: bool = False,
                  servo_moving_fraction: float = 0.0) -> power.SensingBudget:
    """The DC budget of the same rig (power.photodiode_budget) with its ADS1115s
    replaced by the lock-in's microcontroller."""
    dc = power.photodiode_budget(method, n_photodiodes, servo=servo,
                                 servo_moving_fraction=servo_moving_fraction)
    lines = [line for line in dc.lines if line.draw is not power.ADS1115]
    return power.SensingBudget(method + " + lock-in",
                               tuple(lines) + (power.BudgetLine(LOCKIN_MCU, 1.0),))


def bulb_drive(scene) -> dict:
    """The station bulb's power as a beacon: average (radiant_power_w, the same as the
    DC chain's steady bulb) and peak (average / duty for a square wave)."""
    emitter = scene.emitters[0]
    modulation = emitter.modulation or DEFAULT_CARRIER
    average = float(emitter.radiant_power_w)
    return {"average_w": average,
            "peak_w": average * modulation_lib.peak_factor(modulation),
            "modulation": type(modulation).__name__,
            "frequency_hz": float(modulation.frequency_hz)}


def beyond_section(grid, out_dir, servo_moving_fraction: float) -> list[str]:
    """The report's "Beyond the paper" section (markdown lines) from the beyond
    experiment's rows on disk and the detection ranges computed here; [] when the grid
    has no beyond experiment."""
    e = grid.beyond
    if not e.cases and not e.range_scenarios:
        return []
    lines = ["", "## Beyond the paper: modulated beacons and a lock-in receiver", "",
             "The paper reads DC light levels. Here the station's bulb (and, where a "
             "scene has them, other beacons) is switched at a carrier of 1-2 kHz with "
             "the same average power, and a lock-in receiver (aira_drake/sensing/"
             "lockin.py: the OPT101, a 20 kSPS converter, I/Q over 20 ms windows) reads "
             "each carrier apart; steady light adds only its shot noise. The guidance "
             "laws are the same; they read the demodulated amplitudes in place of the "
             "DC readings (docs/sensing.md, \"Lock-in receiver\")."]
    if e.range_scenarios:
        lines += ["", f"Detection range by direct light: a side-facing photodiode "
                  f"{e.range_height_m:g} m up facing the bulb; DC: the mean light above dark "
                  f"at max({SNR:g} sigma, 1 ADC step); lock-in: {SNR:g} sigma of one "
                  "quadrature, shot noise of daylight included; none where daylight "
                  "alone saturates the receiver. A light-only computation, not flights.", "",
                  "| scene | daylight on the PD (W/m^2 effective) | DC range (m) | "
                  "lock-in range (m) | lock-in front end |", "|---|---|---|---|---|"]
        for path in e.range_scenarios:
            lockin_scenario = load_scenario(repo_path(path))
            scene = load_scenario_scene(lockin_scenario)
            rows = [detection_range_m(scene, s, e.range_height_m)
                    for s in (dc_counterpart(lockin_scenario), lockin_scenario)]
            cells = ["saturated" if r.saturated else f"{r.range_m:.1f}" for r in rows]
            lines.append(f"| `{path}` | {rows[0].ambient_w_m2:.2f} | {cells[0]} | "
                         f"{cells[1]} | {lockin_scenario.receiver.feedback_resistance_ohm:.0e}"
                         " Ohm |")
    if e.cases:
        labels = beyond_labels(grid)
        rows = experiment_rows(grid, out_dir, "beyond")
        lines += ["", "Flights side by side (AIRA; the DC side is the same scenario read "
                  "by the paper's chain unless the case names its own; landed = on the "
                  "pad asked for):", "",
                  "| case | starts | DC: landed / episodes | DC outcomes | lock-in: landed "
                  "/ episodes | lock-in outcomes | lock-in mean time (s), error (cm) |",
                  "|---|---|---|---|---|---|---|"]
        for case in e.cases:
            by = {side: [r for r in rows if labels.get(r["key"]) == (case.name, side)]
                  for side in ("dc", "lockin")}
            cells = []
            for side in ("dc", "lockin"):
                got = by[side]
                outcomes = pm.group_by(got, "outcome")
                cells += [f"{sum(map(pm.is_success, got))} / {len(got)}",
                          ", ".join(f"{k} {len(v)}" for k, v in sorted(outcomes.items()))
                          or "not run"]
            t = pm.mean_or_none([r["landing_time_s"] for r in by["lockin"]
                                 if pm.is_success(r)])
            err = pm.mean_or_none([r["landing_error_m"] for r in by["lockin"]
                                   if pm.is_success(r)])
            perf = "-" if t is None else f"{t:.1f}, {100 * err:.1f}"
            lines.append(f"| {case.name} | {', '.join(case.starts)} | {cells[0]} | "
                         f"{cells[1]} | {cells[2]} | {cells[3]} | {perf} |")
    dc = power.photodiode_budget("aira", 3, servo=True,
                                 servo_moving_fraction=servo_moving_fraction)
    li = lockin_budget("aira", 3, servo=True, servo_moving_fraction=servo_moving_fraction)
    drive = bulb_drive(load_scenario_scene(load_scenario(repo_path(
        e.range_scenarios[0] if e.range_scenarios else e.cases[0].scenario))))
    lines += ["", f"Sensing power at the same average bulb power ({drive['average_w']:g} W "
              f"radiant; the {drive['modulation']} at {drive['frequency_hz']:g} Hz peaks "
              f"at {drive['peak_w']:g} W): AIRA's board with the DC chain "
              f"{1e3 * dc.total_w:.1f} mW, with the lock-in {1e3 * li.total_w:.1f} mW "
              f"(the microcontroller's {1e3 * LOCKIN_MCU.power_w:.0f} mW in place of the "
              f"ADS1115's {1e3 * power.ADS1115.power_w:.2f} mW; an estimate, "
              f"{LOCKIN_MCU.source}). The servo still dominates both."]
    return lines
