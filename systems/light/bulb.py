"""The landing station's light source as a system: how much radiant power it emits."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class Bulb(LeafSystem):
    """Radiant power of each emitter of the scene (the IR bulb, lamps).

    The nominal power is a numeric parameter (swept per run without rebuilding the
    Diagram); the optional ``switch`` input scales it, so a scenario can switch the bulb
    off or flicker it.

    .. pydrake_system::

        name: Bulb
        input_ports:
        - switch (optional)
        output_ports:
        - radiant_power_w

    switch: (n,) dimensionless scale per emitter, 1 = on, 0 = off; unconnected = on.
    radiant_power_w: (n,) W.
    """

    def __init__(self, nominal_power_w):
        super().__init__()
        nominal = np.asarray(nominal_power_w, float)
        self._num_emitters = len(nominal)
        self._power_index = self.DeclareNumericParameter(BasicVector(nominal))
        self._switch_port = self.DeclareVectorInputPort("switch", self._num_emitters)
        self._power_port = self.DeclareVectorOutputPort(
            "radiant_power_w", self._num_emitters, self._calc_power)

    def get_switch_input_port(self):
        return self._switch_port

    def get_radiant_power_output_port(self):
        return self._power_port

    def set_nominal_power(self, context, power_w) -> None:
        context.get_mutable_numeric_parameter(self._power_index).SetFromVector(
            np.asarray(power_w, float))

    def _calc_power(self, context, output):
        power = context.get_numeric_parameter(self._power_index).value()
        if self._switch_port.HasValue(context):
            power = power * self._switch_port.Eval(context)
        output.SetFromVector(power)
