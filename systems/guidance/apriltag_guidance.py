"""The camera baseline's guidance law as a system: tag detection in, setpoints out."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from aira_drake import frames
from aira_drake.evaluation.episode import height_above_support_m
from aira_drake.guidance import apriltag_law as law
from aira_drake.guidance.law_interface import GuidanceReport


class AprilTagGuidance(LeafSystem):
    """Runs aira_drake.guidance.apriltag_law at the camera's frame rate.

    .. pydrake_system::

        name: AprilTagGuidance
        input_ports:
        - detection
        - drone_state
        output_ports:
        - setpoint
        - phase

    detection: (4,) [visible, x, y, z] m in the camera frame C (AprilTagDetector).
    drone_state: (13,) free-body state; the drone's own estimate is formed from it here:
    attitude R_WB (IMU) and the altimeter's height above the surface below.
    setpoint: (4,) [vx, vy, vz] m/s in H and yaw rate rad/s, as the photodiode Guidance.
    phase: (1,) index into `phase_names` (aira_drake.guidance.apriltag_law.APRILTAG_PHASES).

    Both this law and the detector update at the frame times, so a detection reaches
    the law one frame later: the detector's processing latency.
    """

    phase_names = law.APRILTAG_PHASES

    def __init__(self, params: law.AprilTagGuidanceParams, rate_hz: float, p_BC, scene):
        super().__init__()
        law.validate_apriltag_params(params)
        # A parameter, not a constant: a sweep sets it per run (set_params).
        self._params_index = self.DeclareAbstractParameter(AbstractValue.Make(params))
        self._p_BC = np.asarray(p_BC, float)
        self._scene = scene
        self._detection_port = self.DeclareVectorInputPort("detection", 4)
        self._state_port = self.DeclareVectorInputPort("drone_state", frames.STATE_SIZE)
        initial = (law.AprilTagState(), law.AprilTagCommand(np.zeros(3), 0.0, "search"))
        self._memory_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0 / rate_hz, 0.0, self._update)
        depends_on_memory = {self.abstract_state_ticket(self._memory_index)}
        self._setpoint_port = self.DeclareVectorOutputPort(
            "setpoint", 4, self._calc_setpoint, prerequisites_of_calc=depends_on_memory)
        self._phase_port = self.DeclareVectorOutputPort(
            "phase", 1, self._calc_phase, prerequisites_of_calc=depends_on_memory)

    def get_detection_input_port(self):
        return self._detection_port

    def get_drone_state_input_port(self):
        return self._state_port

    def get_setpoint_output_port(self):
        return self._setpoint_port

    def get_phase_output_port(self):
        return self._phase_port

    def set_params(self, context, params: law.AprilTagGuidanceParams) -> None:
        law.validate_apriltag_params(params)
        context.get_mutable_abstract_parameter(self._params_index).set_value(params)

    def altitude_m(self, p_WB) -> float:
        """The altimeter: CoM height above the pad or the floor below it."""
        return height_above_support_m(p_WB, self._scene)

    def _update(self, context, state):
        memory, _ = context.get_abstract_state(self._memory_index).get_value()
        x = np.asarray(self._state_port.Eval(context))
        params = context.get_abstract_parameter(self._params_index).get_value()
        new_memory, command = law.apriltag_step(
            params, memory,
            law.TagDetection.from_vector(self._detection_port.Eval(context)),
            frames.rotation_from_quaternion_wxyz(x[frames.QUATERNION_WXYZ]), self._p_BC,
            self.altitude_m(x[frames.POSITION]), context.get_time())
        state.get_mutable_abstract_state(self._memory_index).set_value((new_memory, command))

    def law_state(self, context) -> law.AprilTagState:
        return context.get_abstract_state(self._memory_index).get_value()[0]

    def law_report(self, context) -> GuidanceReport:
        """Empty: the camera law has no line-of-sight jumps, retries, holds or abort."""
        return GuidanceReport()

    def _calc_setpoint(self, context, output):
        command = context.get_abstract_state(self._memory_index).get_value()[1]
        output.SetFromVector(np.r_[command.v_H, command.yaw_rate_rad_s])

    def _calc_phase(self, context, output):
        command = context.get_abstract_state(self._memory_index).get_value()[1]
        output.SetFromVector([law.APRILTAG_PHASES.index(command.phase)])
