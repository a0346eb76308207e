"""The tilt servo of the motorized photodiode."""

import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from aira_drake.sensing.servo import ServoParams, achieved_tilt, play_step, servo_step

_MOTOR, _PLAYED, _ACHIEVED = 0, 1, 2  # indices into the tilt state


class TiltServo(LeafSystem):
    """Rate- and angle-limited first-order tilt servo, 0 (side) to pi/2 (down), with
    play (dead band) and jitter between its motor and the angle it achieves.

    .. pydrake_system::

        name: TiltServo
        input_ports:
        - tilt_command
        - jitter_noise
        output_ports:
        - tilt
        - tilt_estimate

    tilt_command: (1,) rad. jitter_noise: (1,) standard normal draw per update (from a
    RandomSource; left unconnected it reads 0, no jitter). tilt: (1,) rad, the angle the
    photodiode is at (what the light transport needs). tilt_estimate: (1,) rad, the
    motor's angle without play and jitter: what the drone's software can predict from
    its commands (a hobby servo reports nothing back), for the guidance.
    The state [motor, played, achieved] is discrete, updated periodically; the
    ServoParams are an abstract parameter (``set_params``); only the update rate is
    fixed when the system is built.
    """

    def __init__(self, params: ServoParams = ServoParams(), initial_tilt_rad: float = 0.0):
        super().__init__()
        self._params_index = self.DeclareAbstractParameter(AbstractValue.Make(params))
        self._dt = 1.0 / params.update_rate_hz
        self._command_port = self.DeclareVectorInputPort("tilt_command", 1)
        self._noise_port = self.DeclareVectorInputPort("jitter_noise", 1)
        self._tilt_state = self.DeclareDiscreteState(BasicVector([initial_tilt_rad] * 3))
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        depends_on_state = {self.discrete_state_ticket(self._tilt_state)}
        self._tilt_port = self.DeclareVectorOutputPort(
            "tilt", 1, lambda c, o: o.SetAtIndex(0, self._state(c)[_ACHIEVED]),
            prerequisites_of_calc=depends_on_state)
        self._estimate_port = self.DeclareVectorOutputPort(
            "tilt_estimate", 1, lambda c, o: o.SetAtIndex(0, self._state(c)[_MOTOR]),
            prerequisites_of_calc=depends_on_state)

    def get_command_input_port(self):
        return self._command_port

    def get_jitter_noise_input_port(self):
        return self._noise_port

    def get_tilt_output_port(self):
        return self._tilt_port

    def get_tilt_estimate_output_port(self):
        return self._estimate_port

    def set_params(self, context, params: ServoParams) -> None:
        context.get_mutable_abstract_parameter(self._params_index).set_value(params)

    def _state(self, context):
        return context.get_discrete_state(self._tilt_state).get_value()

    def _update(self, context, discrete_state):
        params = context.get_abstract_parameter(self._params_index).get_value()
        motor, played, _ = self._state(context)
        command = self._command_port.Eval(context)[0]
        draw = self._noise_port.Eval(context)[0] if self._noise_port.HasValue(context) \
            else 0.0
        motor = servo_step(motor, command, self._dt, params)
        played = play_step(played, motor, math.radians(params.play_deg))
        discrete_state.get_mutable_vector(self._tilt_state).SetFromVector(
            [motor, played, achieved_tilt(played, draw, params)])

