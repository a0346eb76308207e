"""The flight controller's land detector: what a small drone's firmware does at touchdown.

A flight controller that keeps holding its velocity setpoint on the ground tips the
drone over: on its skids, with friction at the contacts, every attitude correction
pivots the frame, and the velocity estimate's drift commands a tilt it cannot fly
off. Flight stacks therefore detect ground contact and spool down. PX4's multicopter
land detector (src/modules/land_detector, MulticopterLandDetector) goes through three
stages, each held for a trigger time: ground contact (a descent commanded but no
vertical movement; 350 ms) after which the position controller stops commanding
horizontal thrust ("Stop holding position once ground contact is established. This
ensures the system does not tip over on landings", PX4 commit 49a2ca4, 2017); maybe
landed (250 ms more) after which the thrust setpoint is zero; landed (300 ms more),
then disarm. DJI's firmware stops the Mini 2's motors after touchdown likewise.

This module keeps the first two stages, the ones that act on the rotors:

- FLYING: the controller tracks its setpoint;
- GROUND_CONTACT: its horizontal acceleration command is zero (the attitude held
  level), the vertical loop still runs;
- MOTORS_OFF: every rotor command is zero; latched (an episode never takes off again).

Pure functions on plain floats; systems.plant.flight_controller keeps the stage and
its timer in its discrete state.
"""

import dataclasses

FLYING, GROUND_CONTACT, MOTORS_OFF = 0, 1, 2


@dataclasses.dataclass
class LandDetectorParams:
    """Thresholds and trigger times of the land detector."""

    # m/s. "No vertical movement": |vz| below this while a descent faster than it is
    # commanded. PX4's position controller cut the thrust on the ground below a
    # vertical speed of 0.1 m/s (land_z_threshold, mc_pos_control 2017); a steady
    # descent (0.25 m/s, the guidance's) is well above it, a drone on the ground below.
    vertical_speed_max_m_s: float = 0.1
    # And |vz| below this fraction of the commanded descent speed: a slow descent
    # (aira3d's glide sinks at 0.1-0.25 m/s) tracked with a little lag is not a stop.
    # PX4's controller took the same 0.3 of the land speed for "ground contact".
    speed_fraction: float = 0.3
    # s, ground contact must hold this long (PX4 GROUND_CONTACT_TRIGGER_TIME_US, 350 ms).
    # The longest the drone can spend below the threshold in free air is the start of a
    # descent from hover, ~0.1 s for the shipped vehicles (tested).
    ground_contact_s: float = 0.35
    # s, then this long more before the motors stop (PX4
    # MAYBE_LAND_DETECTOR_TRIGGER_TIME_US, 250 ms).
    motors_off_after_s: float = 0.25

    def problems(self) -> list[str]:
        """What is wrong with these values ([] if nothing), naming the field."""
        return [f"{name}: must be > 0, got {getattr(self, name)}"
                for name in ("vertical_speed_max_m_s", "speed_fraction",
                             "ground_contact_s", "motors_off_after_s")
                if not getattr(self, name) > 0.0]


def stopped_descending(params: LandDetectorParams, vz_setpoint_m_s: float,
                       vz_m_s: float) -> bool:
    """A descent commanded and no vertical movement (below vertical_speed_max_m_s and
    speed_fraction of the command): on_ground's first two conditions, checked first
    because they need no thrust (the controller's update is the vehicle's hot path)."""
    speed = params.vertical_speed_max_m_s
    still = min(speed, params.speed_fraction * -vz_setpoint_m_s)
    return vz_setpoint_m_s < -speed and abs(vz_m_s) < still


def on_ground(params: LandDetectorParams, vz_setpoint_m_s: float, vz_m_s: float,
              thrust_n: float, weight_n: float) -> bool:
    """The ground-contact condition of one sample: stopped_descending, and the
    collective thrust commanded below the weight (the vertical loop pushing down
    against something that does not give; PX4's low-thrust condition)."""
    return stopped_descending(params, vz_setpoint_m_s, vz_m_s) and thrust_n < weight_n


def next_stage(params: LandDetectorParams, stage: int, held_s: float, contact: bool,
               dt: float) -> tuple[int, float]:
    """(stage, s the condition has held) after one controller sample of length dt.

    The condition must hold without a break: a bounce back to flying resets the timer
    (PX4's hysteresis), except once the motors are off."""
    if stage == MOTORS_OFF:
        return MOTORS_OFF, held_s + dt
    if not contact:
        return FLYING, 0.0
    held_s += dt
    if held_s >= params.ground_contact_s + params.motors_off_after_s - 1e-9:
        return MOTORS_OFF, held_s
    if held_s >= params.ground_contact_s - 1e-9:
        return GROUND_CONTACT, held_s
    return FLYING, held_s
