"""The drone's conditioning of its photodiode readings before the guidance sees them."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from aira_drake.sensing import pd_mismatch
from aira_drake.sensing import reading_filter
from aira_drake.sensing.reading_constants import ReadingConstants


class ReadingFilter(LeafSystem):
    """Calibration correction, then the paper's rolling-minimum burst filter.

    Each raw ADC reading is first corrected with the start-up calibration's offset and
    gain estimates (aira_drake.sensing.pd_mismatch.corrected_readings_v; the identity without a
    calibration), then passed through aira_drake.sensing.reading_filter.filter_step (unless the
    filter is disabled).

    .. pydrake_system::

        name: ReadingFilter
        input_ports:
        - raw_readings
        output_ports:
        - readings

    raw_readings: (N,) V from the PhotodiodeArray. readings: (N,) V, filtered.
    The memory (an abstract state) takes one sample per ADC period: the update at t_k
    files the reading the PhotodiodeArray held just before t_k, and the output runs the
    same step on the current reading, so the guidance sees the reading of each sample
    with no extra delay. The filter and calibration settings are abstract parameters;
    `reading` (the photodiodes' dark output and noise) is fixed with the hardware.
    """

    def __init__(self, num_photodiodes: int, params: reading_filter.ReadingFilterParams,
                 sample_rate_hz: float, reading: ReadingConstants,
                 calibration: pd_mismatch.PdMismatch | None = None):
        super().__init__()
        reading_filter.validate_reading_filter(params, sample_rate_hz)
        self._n = num_photodiodes
        self._reading = reading
        self._window = reading_filter.window_samples(params, sample_rate_hz)
        calibration = calibration or pd_mismatch.PdMismatch.ideal(num_photodiodes)
        self._params_index = self.DeclareAbstractParameter(AbstractValue.Make(params))
        self._calibration_index = self.DeclareAbstractParameter(
            AbstractValue.Make(calibration))
        self._raw_port = self.DeclareVectorInputPort("raw_readings", num_photodiodes)
        memory = reading_filter.initial_memory(num_photodiodes, self._window)
        self._memory_index = self.DeclareAbstractState(AbstractValue.Make(memory))
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0 / sample_rate_hz, 0.0, self._update)
        self._readings_port = self.DeclareVectorOutputPort("readings", num_photodiodes,
                                                           self._calc_readings)

    def get_raw_readings_input_port(self):
        return self._raw_port

    def get_readings_output_port(self):
        return self._readings_port

    def calibration(self, context) -> pd_mismatch.PdMismatch:
        """The start-up calibration's estimates the readings are corrected with."""
        return context.get_abstract_parameter(self._calibration_index).get_value()

    def _step(self, context):
        params = context.get_abstract_parameter(self._params_index).get_value()
        calibration = context.get_abstract_parameter(self._calibration_index).get_value()
        memory = context.get_abstract_state(self._memory_index).get_value()
        corrected = pd_mismatch.corrected_readings_v(self._raw_port.Eval(context),
                                                     calibration, self._reading.dark_v)
        if not params.enabled:
            return memory, corrected
        return reading_filter.filter_step(memory, corrected, params, self._reading)

    def _update(self, context, state):
        if not context.get_abstract_parameter(self._params_index).get_value().enabled:
            return  # the memory only serves the filter
        memory, _ = self._step(context)
        state.get_mutable_abstract_state(self._memory_index).set_value(memory)

    def _calc_readings(self, context, output):
        output.SetFromVector(np.asarray(self._step(context)[1], float))
