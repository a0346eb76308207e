"""The tilt servo of the motorized photodiode."""

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from aira_drake.servo import ServoParams, servo_step


class TiltServo(LeafSystem):
    """Rate- and angle-limited first-order tilt servo, 0 (side) to pi/2 (down).

    .. pydrake_system::

        name: TiltServo
        input_ports:
        - tilt_command
        output_ports:
        - tilt

    tilt_command, tilt: (1,) rad; the tilt is discrete state updated periodically.
    The ServoParams are an abstract parameter (set per run with ``set_params``); only
    the update rate is fixed when the system is built.
    """

    def __init__(self, params: ServoParams = ServoParams(), initial_tilt_rad: float = 0.0):
        super().__init__()
        self._params_index = self.DeclareAbstractParameter(AbstractValue.Make(params))
        self._dt = 1.0 / params.update_rate_hz
        self._command_port = self.DeclareVectorInputPort("tilt_command", 1)
        self._tilt_state = self.DeclareDiscreteState(BasicVector([initial_tilt_rad]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        self._tilt_port = self.DeclareStateOutputPort("tilt", self._tilt_state)

    def get_command_input_port(self):
        return self._command_port

    def get_tilt_output_port(self):
        return self._tilt_port

    def set_params(self, context, params: ServoParams) -> None:
        context.get_mutable_abstract_parameter(self._params_index).set_value(params)

    def _update(self, context, discrete_state):
        params = context.get_abstract_parameter(self._params_index).get_value()
        tilt = context.get_discrete_state(self._tilt_state).GetAtIndex(0)
        command = self._command_port.Eval(context)[0]
        discrete_state.get_mutable_vector(self._tilt_state).SetAtIndex(
            0, servo_step(tilt, command, self._dt, params))
