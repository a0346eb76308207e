"""The guidance law as a system: photodiode readings in, flight setpoints out."""


import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from aira_drake import frames
from aira_drake.evaluation.episode import height_above_support_m
from aira_drake.guidance import photodiode_law, relay
from aira_drake.guidance.commands import Command
from aira_drake.guidance.law_interface import GuidanceReport
from aira_drake.guidance.params import GuidanceParams
from aira_drake.guidance.roles import rig_roles
from aira_drake.guidance.state import PHASES, Estimate, GuidanceState
from aira_drake.sensing.reading_constants import ReadingConstants


class Guidance(LeafSystem):
    """Runs one of the pure guidance laws of aira_drake.guidance.photodiode_law at a fixed rate.

    The law's memory (phase, sweep logs, filters) and its latest command live in an
    abstract state updated by a periodic unrestricted update; the outputs read it. The
    tuning (GuidanceParams) is an abstract parameter; what the law flies with is fixed
    here: the rig's roles, worked out once, and `reading`, the constants of the
    readings (built from the same Opt101Params and AdcParams as the PhotodiodeArray).

    .. pydrake_system::

        name: Guidance
        input_ports:
        - readings
        - servo_tilt
        - drone_state
        output_ports:
        - setpoint
        - tilt_command
        - phase

    readings: (N,) V from the PhotodiodeArray; with a relay route, (C N,) V, every
    lock-in channel's readings, channel-major (LockInReceiver's all_readings).
    servo_tilt: (1,) rad measured tilt.
    drone_state: (13,) free-body state as the drone estimates it (in the landing Diagram
    systems.plant.state_estimator's, with the drifting velocity); the law's Estimate
    (altimeter height above the surface below it, heading, velocity in H) is formed
    from it here.
    setpoint: (4,) [vx, vy, vz] m/s in the heading frame H and yaw rate rad/s.
    tilt_command: (1,) rad. phase: (1,) index into `phase_names`
    (aira_drake.guidance.state.PHASES).

    Relay route (route_channels, with the lock-in receiver; aira_drake.guidance.relay):
    the law follows the readings of route_channels[0] first; when it starts its descent
    over that beacon (relay.HANDOVER_PHASE) it starts a fresh search on the next channel
    (relay.relay_handover), until the last, the landing beacon. While it searches, the
    downward photodiodes keep centring on the relay just reached (relay.held_over_relay).
    """

    phase_names = PHASES

    def __init__(self, rig, params: GuidanceParams, rate_hz: float, scene,
                 reading: ReadingConstants, route_channels=None, num_channels: int = 1):
        super().__init__()
        self._route = list(route_channels) if route_channels else None
        self._roles = rig_roles(rig)
        self._reading = reading
        self._dt = 1.0 / rate_hz
        self._scene = scene
        self._params_index = self.DeclareAbstractParameter(AbstractValue.Make(params))
        n = self._n = len(rig.mounts)
        self._readings_port = self.DeclareVectorInputPort(
            "readings", n * num_channels if self._route else n)
        self._tilt_port = self.DeclareVectorInputPort("servo_tilt", 1)
        self._state_port = self.DeclareVectorInputPort("drone_state", frames.STATE_SIZE)
        initial_state = photodiode_law.initial_guidance_state(params, self._roles, reading)
        initial = _Memory(initial_state, _hold_command(initial_state.phase), 0)
        self._memory_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._dt, 0.0, self._update)
        # The outputs read only the abstract state: cache them until it changes, not
        # until the next time step (the episode monitor reads the phase every step).
        depends_on_memory = {self.abstract_state_ticket(self._memory_index)}
        self._setpoint_port = self.DeclareVectorOutputPort(
            "setpoint", 4, self._calc_setpoint, prerequisites_of_calc=depends_on_memory)
        self._tilt_command_port = self.DeclareVectorOutputPort(
            "tilt_command", 1, self._calc_tilt_command,
            prerequisites_of_calc=depends_on_memory)
        self._phase_port = self.DeclareVectorOutputPort(
            "phase", 1, self._calc_phase, prerequisites_of_calc=depends_on_memory)

    def get_readings_input_port(self):
        return self._readings_port

    def get_tilt_input_port(self):
        return self._tilt_port

    def get_drone_state_input_port(self):
        return self._state_port

    def get_setpoint_output_port(self):
        return self._setpoint_port

    def get_tilt_command_output_port(self):
        return self._tilt_command_port

    def get_phase_output_port(self):
        return self._phase_port

    def set_params(self, context, params: GuidanceParams) -> None:
        context.get_mutable_abstract_parameter(self._params_index).set_value(params)
        self.reset_memory(context)

    def reset_memory(self, context) -> None:
        params = context.get_abstract_parameter(self._params_index).get_value()
        initial_state = photodiode_law.initial_guidance_state(params, self._roles,
                                                              self._reading)
        context.get_mutable_abstract_state(self._memory_index).set_value(
            _Memory(initial_state, _hold_command(initial_state.phase), 0))

    def estimate(self, drone_state) -> Estimate:
        """What the drone knows: altimeter height, heading, velocity in H."""
        x = np.asarray(drone_state)
        p_WB, v_WB = x[frames.POSITION], x[frames.VELOCITY]
        yaw = frames.yaw_from_quaternion_wxyz(x[frames.QUATERNION_WXYZ])
        R_WB = frames.rotation_from_quaternion_wxyz(x[frames.QUATERNION_WXYZ])
        return Estimate(altitude_m=height_above_support_m(p_WB, self._scene), yaw_rad=yaw,
                        v_H=frames.heading_velocity(v_WB, yaw), up_B=R_WB[2].copy())

    def _update(self, context, state):
        params = context.get_abstract_parameter(self._params_index).get_value()
        stored = context.get_abstract_state(self._memory_index).get_value()
        all_readings = np.array(self._readings_port.Eval(context))
        estimate = self.estimate(self._state_port.Eval(context))
        leg = stored.leg
        readings = self._channel_readings(all_readings, leg) if self._route else all_readings
        new_memory, command = photodiode_law.guidance_step(
            params, self._roles, self._reading, stored.state, readings,
            float(self._tilt_port.Eval(context)[0]), estimate, context.get_time(), self._dt)
        if self._route and leg > 0:
            command = relay.held_over_relay(params, self._roles, self._reading, command,
                                            self._channel_readings(all_readings, leg - 1),
                                            estimate.altitude_m)
        if (self._route and leg < len(self._route) - 1
                and new_memory.phase == relay.HANDOVER_PHASE):
            new_memory = relay.relay_handover(params, self._roles, self._reading, new_memory)
            command = _hold_command(new_memory.phase)
            leg += 1
        state.get_mutable_abstract_state(self._memory_index).set_value(
            _Memory(new_memory, command, leg))

    def _channel_readings(self, all_readings, leg: int):
        """(N,) V: the readings of the relay route's leg `leg`'s beacon."""
        channel = self._route[leg]
        return all_readings[channel * self._n:(channel + 1) * self._n]

    def law_state(self, context) -> GuidanceState:
        """The guidance law's memory (phase history, line-of-sight jumps, ...)."""
        return context.get_abstract_state(self._memory_index).get_value().state

    def law_report(self, context) -> GuidanceReport:
        """What the law did besides flying (line-of-sight jumps, retries, holds, abort)."""
        return photodiode_law.guidance_report(self.law_state(context))

    def _command(self, context) -> Command:
        return context.get_abstract_state(self._memory_index).get_value().command

    def _calc_setpoint(self, context, output):
        command = self._command(context)
        v = command.v_H
        output.SetFromVector([v[0], v[1], v[2], command.yaw_rate_rad_s])

    def _calc_tilt_command(self, context, output):
        output.SetFromVector([self._command(context).tilt_rad])

    def _calc_phase(self, context, output):
        output.SetFromVector([PHASES.index(self._command(context).phase)])


class _Memory:
    """The guidance law's state and latest command, shared rather than deep-copied.

    Drake copies abstract state (deepcopy for Python values) whenever it clones a
    context or prepares an update. guidance_step never mutates its input state or the
    commands it returned (tests/core/test_guidance.py checks this), so a copy may share
    them: copying costs nothing instead of a deep copy of every array at every update.
    """

    __slots__ = ("state", "command", "leg")

    def __init__(self, state, command, leg: int):
        self.state = state
        self.command = command
        self.leg = leg  # the relay route's leg being flown

    def __deepcopy__(self, memo):
        return _Memory(self.state, self.command, self.leg)

    def __copy__(self):
        return _Memory(self.state, self.command, self.leg)


def _hold_command(phase: str) -> Command:
    """Hover in place, photodiode side-facing, before the first guidance update."""
    return Command(v_H=np.zeros(3), yaw_rate_rad_s=0.0, tilt_rad=0.0, phase=phase)
