"""The drone's own state estimate: the true state with a drifting velocity."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from aira_drake.vehicle import disturbances
from aira_drake import frames


class VelocityDriftEstimator(LeafSystem):
    """The plant's free-body state with a random-walk bias on the horizontal velocity.

    Stands in for the flight controller's optical-flow + IMU estimator: attitude,
    rates and altitude are taken as exact, the horizontal velocity drifts
    (aira_drake.vehicle.disturbances.Disturbances.velocity_drift_m_s_sqrt_s explains the rate).
    The flight controller and the guidance read this estimate; the light transport,
    the crash check and the touchdown use the true state.

    .. pydrake_system::

        name: VelocityDriftEstimator
        input_ports:
        - drone_state
        - noise
        output_ports:
        - estimated_state

    drone_state, estimated_state: (13,) free-body state (aira_drake.frames), the
    estimate with v_WB[0:2] + bias. noise: (2,) standard normal draws from a Drake
    RandomSource with the same period (seeded through the Context). Discrete state:
    the bias (2,) m/s in W, a random walk updated every period_s.
    """

    def __init__(self, rate_m_s_sqrt_s: float, period_s: float):
        super().__init__()
        self._rate = float(rate_m_s_sqrt_s)
        self._dt = float(period_s)
        self._state_port = self.DeclareVectorInputPort("drone_state", frames.STATE_SIZE)
        self._noise_port = self.DeclareVectorInputPort("noise", 2)
        self._bias = self.DeclareDiscreteState(BasicVector(np.zeros(2)))
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        self._estimate_port = self.DeclareVectorOutputPort(
            "estimated_state", frames.STATE_SIZE, self._calc_estimate)

    def get_drone_state_input_port(self):
        return self._state_port

    def get_noise_input_port(self):
        return self._noise_port

    def get_estimated_state_output_port(self):
        return self._estimate_port

    def bias_m_s(self, context) -> np.ndarray:
        """(2,) m/s, the current bias of the horizontal velocity estimate, in W."""
        return np.array(context.get_discrete_state(self._bias).value())

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._bias).SetFromVector(disturbances.drift_step(
            context.get_discrete_state(self._bias).value(), self._rate, self._dt,
            self._noise_port.Eval(context)))

    def _calc_estimate(self, context, output):
        x = self._state_port.Eval(context).copy()
        b = context.get_discrete_state(self._bias).value()
        x[10] += b[0]
        x[11] += b[1]
        output.SetFromVector(x)
