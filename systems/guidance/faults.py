"""Scheduled faults as small systems between the existing ones.

Each applies one kind of aira_drake.faults spec to one signal, as a function of time:

- EmitterFaults: bulb off / flicker, lamp on -> the Bulb's ``switch`` input.
- IrradianceFaults: dead photodiodes -> zero irradiance into the PhotodiodeArray.
- ReadingFaults: stuck readings, between the PhotodiodeArray and the Guidance.
- ServoFaultGate: a stuck servo, between the Guidance's tilt command and the servo.

MakeLandingDiagram inserts a stage only when the scenario schedules a fault of its kind.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from aira_drake import faults as faults_lib


class EmitterFaults(LeafSystem):
    """Per-emitter power factor from the scheduled bulb and lamp faults.

    .. pydrake_system::

        name: EmitterFaults
        output_ports:
        - switch

    switch: (n,) dimensionless, 1 = nominal power (aira_drake.faults.emitter_scales).
    """

    def __init__(self, faults, num_emitters: int):
        super().__init__()
        self._faults = list(faults)
        self._n = num_emitters
        self._switch_port = self.DeclareVectorOutputPort(
            "switch", num_emitters, self._calc_switch,
            prerequisites_of_calc={self.time_ticket()})

    def get_switch_output_port(self):
        return self._switch_port

    def _calc_switch(self, context, output):
        output.SetFromVector(faults_lib.emitter_scales(self._faults, self._n,
                                                       context.get_time()))


class IrradianceFaults(LeafSystem):
    """Dead photodiodes receive no light (their amplifiers keep the dark output).

    .. pydrake_system::

        name: IrradianceFaults
        input_ports:
        - irradiance
        output_ports:
        - effective_irradiance

    irradiance, effective_irradiance: (N,) W/m^2 at each photodiode.
    """

    def __init__(self, faults, num_photodiodes: int):
        super().__init__()
        self._faults = list(faults)
        self._n = num_photodiodes
        self._in = self.DeclareVectorInputPort("irradiance", num_photodiodes)
        self._out = self.DeclareVectorOutputPort("effective_irradiance", num_photodiodes,
                                                 self._calc)

    def get_irradiance_input_port(self):
        return self._in

    def get_irradiance_output_port(self):
        return self._out

    def _calc(self, context, output):
        e = np.array(self._in.Eval(context))
        e[faults_lib.photodiodes_with(faults_lib.PhotodiodeDead, self._faults, self._n,
                                      context.get_time())] = 0.0
        output.SetFromVector(e)


class ReadingFaults(LeafSystem):
    """Stuck readings: a fixed value, or the last good reading held.

    .. pydrake_system::

        name: ReadingFaults
        input_ports:
        - readings
        output_ports:
        - readings

    readings (both): (N,) V. Discrete state: the last reading of each photodiode while
    it was not stuck, sampled at the ADC rate, so a hold freezes the reading of the
    last sample before the fault (no delay otherwise: the output passes the input).
    """

    def __init__(self, faults, num_photodiodes: int, sample_rate_hz: float,
                 initial_readings_v):
        super().__init__()
        self._faults = list(faults)
        self._n = num_photodiodes
        self._in = self.DeclareVectorInputPort("readings", num_photodiodes)
        self._held = self.DeclareDiscreteState(BasicVector(np.asarray(initial_readings_v,
                                                                      float)))
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / sample_rate_hz, 0.0, self._update)
        self._out = self.DeclareVectorOutputPort("readings", num_photodiodes, self._calc)

    def get_readings_input_port(self):
        return self._in

    def get_readings_output_port(self):
        return self._out

    def _update(self, context, discrete_state):
        stuck = faults_lib.photodiodes_with(faults_lib.PhotodiodeStuck, self._faults, self._n,
                                            context.get_time())
        held = np.array(context.get_discrete_state(self._held).value())
        held[~stuck] = np.asarray(self._in.Eval(context))[~stuck]
        discrete_state.get_mutable_vector(self._held).SetFromVector(held)

    def _calc(self, context, output):
        held = context.get_discrete_state(self._held).value()
        output.SetFromVector(faults_lib.stuck_readings(
            self._faults, self._in.Eval(context), held, context.get_time()))


class ServoFaultGate(LeafSystem):
    """A stuck servo: while the fault is active the servo is commanded to where it is,
    so it holds its angle whatever the guidance asks.

    .. pydrake_system::

        name: ServoFaultGate
        input_ports:
        - tilt_command
        - tilt
        output_ports:
        - tilt_command

    tilt_command (in): (1,) rad from the guidance. tilt: (1,) rad, the servo's angle.
    tilt_command (out): (1,) rad to the servo.
    """

    def __init__(self, faults):
        super().__init__()
        self._faults = list(faults)
        self._command_in = self.DeclareVectorInputPort("tilt_command", 1)
        self._tilt_in = self.DeclareVectorInputPort("tilt", 1)
        self._out = self.DeclareVectorOutputPort("tilt_command", 1, self._calc)

    def get_command_input_port(self):
        return self._command_in

    def get_tilt_input_port(self):
        return self._tilt_in

    def get_command_output_port(self):
        return self._out

    def _calc(self, context, output):
        stuck = faults_lib.servo_stuck(self._faults, context.get_time())
        output.SetFromVector((self._tilt_in if stuck else self._command_in).Eval(context))
