"""Scheduled faults of a scenario, and what each does at a time t (plain numpy).

A scenario lists faults as tagged YAML mappings, e.g.

    faults:
      - !BulbOff {start_s: 6, duration_s: 4}
      - !BulbFlicker {start_s: 2, duration_s: 5, frequency_hz: 3, depth: 0.8}
      - !PhotodiodeDead {start_s: 4, index: 1}
      - !PhotodiodeStuck {start_s: 4, duration_s: 2, index: 0}    # holds the last reading
      - !ServoStuck {start_s: 3, duration_s: 2}
      - !LampOn {start_s: 5, emitter: 1}
      - !Gust {start_s: 5, duration_s: 2, peak_velocity_m_s: [2, 0, 0]}

Times in s from the episode start; a fault is active on [start_s, start_s + duration_s)
(duration_s omitted: to the end). The systems in ``systems/guidance/faults.py`` apply them; the
episode result lists them with the interval each was active (``fault_records``).
"""

import dataclasses
import math
import typing

import numpy as np

from aira_drake.vehicle.disturbances import Gust, gust_problems


@dataclasses.dataclass
class BulbOff:
    """An emitter (default the pad's bulb, index 0) switched off."""

    start_s: float = 0.0
    duration_s: float = math.inf
    emitter: int = 0  # index into the scene's emitters


@dataclasses.dataclass
class BulbFlicker:
    """An emitter's power modulated 1 - depth (1 - cos(2 pi f t)) / 2: a loose contact
    or a failing driver. At depth 1 it goes fully dark once per period."""

    start_s: float = 0.0
    duration_s: float = math.inf
    frequency_hz: float = 2.0  # Hz
    depth: float = 1.0  # fraction of the power lost at the dimmest point, (0, 1]
    emitter: int = 0


@dataclasses.dataclass
class LampOn:
    """A second emitter (a lamp in the scene) off until start_s, then on at
    power_scale times its nominal power for the interval."""

    start_s: float = 0.0
    duration_s: float = math.inf
    emitter: int = 1  # index into the scene's emitters
    power_scale: float = 1.0


@dataclasses.dataclass
class PhotodiodeDead:
    """A photodiode that gives no photocurrent (broken junction or lead): its OPT101
    amplifier still outputs the dark level and its noise."""

    start_s: float = 0.0
    duration_s: float = math.inf
    index: int = 0  # index into the rig's mounts


@dataclasses.dataclass
class PhotodiodeStuck:
    """A reading frozen by the acquisition (a hung ADC conversion or I2C read returns
    the same word): value_v when given, else the last reading before start_s."""

    start_s: float = 0.0
    duration_s: float = math.inf
    index: int = 0
    value_v: float | None = None  # V; None: hold the last reading


@dataclasses.dataclass
class ServoStuck:
    """The tilt servo holds its angle and ignores commands (stalled gear, brown-out)."""

    start_s: float = 0.0
    duration_s: float = math.inf


Fault = typing.Union[BulbOff, BulbFlicker, LampOn, PhotodiodeDead, PhotodiodeStuck,
                     ServoStuck, Gust]
FAULT_KINDS = {BulbOff: "bulb_off", BulbFlicker: "bulb_flicker", LampOn: "lamp_on",
               PhotodiodeDead: "photodiode_dead", PhotodiodeStuck: "photodiode_stuck",
               ServoStuck: "servo_stuck", Gust: "gust"}


def fault_kind(fault) -> str:
    return FAULT_KINDS[type(fault)]


def end_s(fault) -> float:
    return fault.start_s + fault.duration_s


def is_active(fault, t_s: float) -> bool:
    return fault.start_s <= t_s < end_s(fault)


def fault_problems(fault, num_emitters: int | None = None,
                   num_photodiodes: int | None = None) -> list[tuple[str, str]]:
    """[(key, problem), ...] of one fault spec (empty when it can be used). The emitter
    and photodiode indices are checked when the counts are given."""
    if isinstance(fault, Gust):
        return gust_problems(fault)
    problems = []
    if not (math.isfinite(fault.start_s) and fault.start_s >= 0.0):
        problems.append(("start_s", f"must be >= 0 s, got {fault.start_s}"))
    if not fault.duration_s > 0.0:
        problems.append(("duration_s", f"must be > 0 s, got {fault.duration_s}"))
    if isinstance(fault, (BulbOff, BulbFlicker, LampOn)):
        if num_emitters is not None and not 0 <= fault.emitter < num_emitters:
            problems.append(("emitter", f"no emitter {fault.emitter}; the scene has "
                             f"{num_emitters} (indices 0..{num_emitters - 1})"))
    if isinstance(fault, (PhotodiodeDead, PhotodiodeStuck)):
        if num_photodiodes is not None and not 0 <= fault.index < num_photodiodes:
            problems.append(("index", f"no photodiode {fault.index}; the rig has "
                             f"{num_photodiodes} (indices 0..{num_photodiodes - 1})"))
    if isinstance(fault, BulbFlicker):
        if not (math.isfinite(fault.frequency_hz) and fault.frequency_hz > 0.0):
            problems.append(("frequency_hz", f"must be > 0 Hz, got {fault.frequency_hz}"))
        if not 0.0 < fault.depth <= 1.0:
            problems.append(("depth", f"must be in (0, 1], got {fault.depth}"))
    if isinstance(fault, LampOn) and not fault.power_scale >= 0.0:
        problems.append(("power_scale", f"must be >= 0, got {fault.power_scale}"))
    if isinstance(fault, PhotodiodeStuck) and fault.value_v is not None:
        if not math.isfinite(fault.value_v):
            problems.append(("value_v", f"must be a finite voltage, got {fault.value_v}"))
    return problems


# ----------------------------------------------------------------------------------
# What the faults do at time t.
# ----------------------------------------------------------------------------------


def emitter_scales(faults, num_emitters: int, t_s: float) -> np.ndarray:
    """(num_emitters,) factor on each emitter's nominal power at t (1: untouched).

    An emitter named by any LampOn is off outside its intervals; BulbOff zeroes and
    BulbFlicker multiplies on top."""
    scale = np.ones(num_emitters)
    lamps = {f.emitter for f in faults if isinstance(f, LampOn)}
    for i in lamps:
        on = [f.power_scale for f in faults
              if isinstance(f, LampOn) and f.emitter == i and is_active(f, t_s)]
        scale[i] = max(on) if on else 0.0
    for f in faults:
        if isinstance(f, BulbOff) and is_active(f, t_s):
            scale[f.emitter] = 0.0
        elif isinstance(f, BulbFlicker) and is_active(f, t_s):
            phase = 2.0 * math.pi * f.frequency_hz * (t_s - f.start_s)
            scale[f.emitter] *= 1.0 - f.depth * 0.5 * (1.0 - math.cos(phase))
    return scale


def photodiodes_with(kind, faults, num_photodiodes: int, t_s: float) -> np.ndarray:
    """(N,) bool, the photodiodes with an active fault of `kind` (PhotodiodeDead: no
    photocurrent; PhotodiodeStuck: a frozen reading) at t."""
    mask = np.zeros(num_photodiodes, bool)
    for f in faults:
        if isinstance(f, kind) and is_active(f, t_s):
            mask[f.index] = True
    return mask


def stuck_readings(faults, readings_v, held_v, t_s: float) -> np.ndarray:
    """(N,) V: the readings with each active PhotodiodeStuck applied (its value, or the
    held reading `held_v`)."""
    out = np.array(readings_v, float)
    for f in faults:
        if isinstance(f, PhotodiodeStuck) and is_active(f, t_s):
            out[f.index] = held_v[f.index] if f.value_v is None else f.value_v
    return out


def servo_stuck(faults, t_s: float) -> bool:
    return any(isinstance(f, ServoStuck) and is_active(f, t_s) for f in faults)


def gusts_of(faults) -> list:
    return [f for f in faults if isinstance(f, Gust)]


def affects_emitters(faults) -> bool:
    return any(isinstance(f, (BulbOff, BulbFlicker, LampOn)) for f in faults)


def fault_records(faults, sim_time_s: float) -> list[dict]:
    """One JSON-ready record per scheduled fault: its kind and fields, and
    ``active_s`` = [from, to] s of the time it was active in the episode (None when
    the episode ended before it began)."""
    records = []
    for f in faults:
        record = {"kind": fault_kind(f)}
        for key, value in dataclasses.asdict(f).items():
            record[key] = None if isinstance(value, float) and math.isinf(value) else value
        begin, end = f.start_s, min(end_s(f), sim_time_s)
        record["active_s"] = [float(begin), float(end)] if begin < sim_time_s else None
        records.append(record)
    return records
