"""The drone's low-level flight controller: velocity and yaw-rate setpoints -> rotors.

It stands in for what the paper's drones accept over MAVLink (body-frame velocity and
yaw rate, via Rosetta Drone on the DJI Mini 2). The control law itself is
aira_drake.vehicle.control.cascaded_control (plain numpy); this system samples it.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from aira_drake import frames
from aira_drake.scene import schema as scene_mod
from aira_drake.vehicle.airframe import VehicleParams, hover_thrust_per_rotor_n
from aira_drake.vehicle import land_detector
from aira_drake.vehicle.control import (FlightControllerGains, advance_yaw_setpoint,
                                        hover_trim_integral, rotor_thrusts_with_integral,
                                        yaw_of)
from aira_drake.vehicle.land_detector import LandDetectorParams
from systems.plant.quadrotor import (DEFAULT_PLANT_TIME_STEP_S, AddFlightPlant, AddQuadrotor,
                               ConnectQuadrotorToPlant, QuadrotorHandles)
from systems.plant.scene_plant import AddSceneToPlant

# Hz. Small flight controllers run attitude at hundreds of Hz and velocity at 50-100 Hz
# (Crazyflie firmware: POSITION_RATE 100 Hz). Here one rate serves the whole cascade, and
# one Python update costs ~75 us of CPU with Drake's binding overhead, more than a 10 ms
# plant step (~27 us): it sets the simulation speed. So we take 50 Hz: still ~25x the fastest loop (Mini 2 attitude, 13 rad/s = 2 Hz), and
# velocity step responses match 100 Hz within 2 % (tests/systems/test_flight_controller.py).
DEFAULT_CONTROLLER_RATE_HZ = 50.0

STATE_SIZE = 13  # free-body state: q_WB (w, x, y, z), p_WB, w_WB (in W), v_WB (in W)


class FlightController(LeafSystem):
    """Cascaded controller tracking [vx_H, vy_H, vz_H (m/s, heading frame), yaw_rate (rad/s)].

    .. pydrake_system::

        name: FlightController
        input_ports:
        - drone_state
        - setpoint
        output_ports:
        - rotor_thrust_command

    drone_state (13): the plant's state of the drone's model instance, positions
    [qw qx qy qz x y z] (quaternion of R_WB, p_WB m) then velocities [wx wy wz vx vy vz]
    (w_WB rad/s and v_WB m/s, both expressed in W). setpoint (4): [vx_H, vy_H, vz_H]
    m/s in the heading frame H, and the yaw rate rad/s. rotor_thrust_command (4): N per
    rotor, PX4 quad-X order, held between updates.

    Discrete state: the command (4, N), the heading setpoint (1, rad), which
    integrates the yaw-rate setpoint and is initialised to the heading at
    initialisation, and the integrated attitude error (3, rad s, body axes) and
    vertical velocity error (1, m) of the integral action (FlightControllerGains);
    initial_integral sets its default (vehicle.hover_trim_integral: trimmed in hover),
    and the land detector's stage and the time its condition has held (2;
    aira_drake.vehicle.land_detector: at touchdown the controller stops commanding
    horizontal thrust, then stops the motors, as flight stacks do; land_detector=None
    flies on against the ground). A periodic update at rate_hz evaluates the control
    law.
    """

    def __init__(self, params: VehicleParams, gains: FlightControllerGains | None = None,
                 rate_hz: float = DEFAULT_CONTROLLER_RATE_HZ,
                 gravity_m_s2: float = 9.81, initial_integral=None,
                 land_detector: LandDetectorParams | None = LandDetectorParams()):
        super().__init__()
        if land_detector is not None and land_detector.problems():
            raise ValueError("land_detector." + "; ".join(land_detector.problems()))
        self._land_detector = land_detector
        self._params = params
        self._gains = gains if gains is not None else FlightControllerGains.for_vehicle(params)
        self._dt = 1.0 / rate_hz
        self._g = gravity_m_s2
        self._state_port = self.DeclareVectorInputPort("drone_state", STATE_SIZE)
        self._setpoint_port = self.DeclareVectorInputPort("setpoint", 4)
        hover = np.full(4, hover_thrust_per_rotor_n(params, gravity_m_s2))
        self._command_index = self.DeclareDiscreteState(BasicVector(hover))
        self._yaw_index = self.DeclareDiscreteState(1)
        # Integrated errors: attitude (3, rad s, body axes), vertical velocity (1, m).
        self._integral_index = self.DeclareDiscreteState(BasicVector(
            np.zeros(4) if initial_integral is None else np.asarray(initial_integral, float)))
        self._land_index = self.DeclareDiscreteState(2)  # [stage, s held]
        self._command_port = self.DeclareStateOutputPort("rotor_thrust_command",
                                                         self._command_index)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)

    def get_drone_state_input_port(self):
        return self._state_port

    def get_setpoint_input_port(self):
        return self._setpoint_port

    def get_rotor_thrust_command_output_port(self):
        return self._command_port

    @staticmethod
    def _attitude(q):
        """R_WB as nested lists from the state's quaternion [w, x, y, z] (a list)."""
        w, qx, qy, qz = q
        n2 = w * w + qx * qx + qy * qy + qz * qz
        s = 2.0 / n2  # the plant keeps |q| = 1; this makes R orthonormal regardless
        return [[1 - s * (qy * qy + qz * qz), s * (qx * qy - w * qz), s * (qx * qz + w * qy)],
                [s * (qx * qy + w * qz), 1 - s * (qx * qx + qz * qz), s * (qy * qz - w * qx)],
                [s * (qx * qz - w * qy), s * (qy * qz + w * qx), 1 - s * (qx * qx + qy * qy)]]

    def _initialize(self, context, discrete_state):
        x = self._state_port.Eval(context)
        R_WB = self._attitude(x[frames.QUATERNION_WXYZ].tolist())
        discrete_state.get_mutable_value(self._yaw_index)[0] = yaw_of(R_WB)

    def _update(self, context, discrete_state):
        # Few binding calls and plain floats: this runs at rate_hz inside the simulation
        # and its cost sets the simulation speed (scripts/bench_flight.py).
        x = self._state_port.Eval(context).tolist()
        sp = self._setpoint_port.Eval(context).tolist()
        yaw_state = discrete_state.get_mutable_value(self._yaw_index)
        R_WB = self._attitude(x[frames.QUATERNION_WXYZ])
        yaw = yaw_of(R_WB)
        max_err = self._gains.max_yaw_error_rad
        # This sample's heading setpoint: the held one, kept within reach of the heading.
        yaw_des = advance_yaw_setpoint(float(yaw_state[0]), yaw, 0.0, 0.0, max_err)
        command = discrete_state.get_mutable_value(self._command_index)
        stage = self._land_stage(discrete_state, sp[2], x[frames.VELOCITY][2], command)
        if stage == land_detector.MOTORS_OFF:
            command[:] = 0.0
        else:
            integral = discrete_state.get_mutable_value(self._integral_index)
            command[:], integral[:] = rotor_thrusts_with_integral(
                self._params, self._gains, R_WB, x[frames.ANGULAR_VELOCITY],
                x[frames.VELOCITY], sp[0:3], yaw_des, sp[3], self._g, integral.tolist(),
                self._dt, horizontal=stage == land_detector.FLYING)
        yaw_state[0] = advance_yaw_setpoint(yaw_des, yaw, sp[3], self._dt, max_err)

    def _land_stage(self, discrete_state, vz_setpoint, vz, command) -> int:
        """The land detector's stage for this sample (FLYING without a detector);
        command: the rotor thrusts commanded last (N). In flight, with the detector's
        state at rest, nothing is read beyond the velocities or written."""
        detector = self._land_detector
        if detector is None:
            return land_detector.FLYING
        land = discrete_state.get_mutable_value(self._land_index)
        stage, held_s = land.tolist()
        contact = (land_detector.stopped_descending(detector, vz_setpoint, vz)
                   and float(command.sum()) < self._params.mass_kg * self._g)
        if not contact and stage == land_detector.FLYING and held_s == 0.0:
            return land_detector.FLYING
        stage, held_s = land_detector.next_stage(detector, int(stage), held_s, contact,
                                                 self._dt)
        land[0], land[1] = stage, held_s
        return stage


def AddFlightController(builder, quad: QuadrotorHandles, plant, params: VehicleParams,
                        gains: FlightControllerGains | None = None,
                        rate_hz: float = DEFAULT_CONTROLLER_RATE_HZ,
                        drone_state_port=None, initial_integral=None) -> FlightController:
    """Adds a FlightController for `quad` (plant finalized) and wires it.

    Connects drone_state_port (default: the plant state of quad's model instance; a
    state estimate's output instead, e.g. systems.plant.state_estimator) -> drone_state and
    rotor_thrust_command -> quad.rotor_command_input, and completes the quadrotor's
    plant wiring (ConnectQuadrotorToPlant). The setpoint input is left to the caller.
    """
    ConnectQuadrotorToPlant(builder, plant, quad)
    gravity = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    controller = builder.AddSystem(FlightController(params, gains, rate_hz, gravity,
                                                    initial_integral))
    controller.set_name("flight_controller")
    if drone_state_port is None:
        drone_state_port = plant.get_state_output_port(quad.model_instance)
    builder.Connect(drone_state_port, controller.get_drone_state_input_port())
    builder.Connect(controller.get_rotor_thrust_command_output_port(),
                    quad.rotor_command_input)
    return controller


def MakeFlightDiagram(params: VehicleParams, scene=None, *,
                      time_step_s: float = DEFAULT_PLANT_TIME_STEP_S,
                      rate_hz: float = DEFAULT_CONTROLLER_RATE_HZ,
                      gains: FlightControllerGains | None = None,
                      motor_thrust_scales=None):
    """A Diagram of the vehicle alone: plant (+ scene), propellers, lag, controller.

    Exported ports: input "setpoint" (4) as FlightController's; outputs "drone_state"
    (13) and "rotor_thrust" (4, N, the lagged thrusts the propellers apply). With no
    scene the ground is a half space at z = 0. motor_thrust_scales: see AddQuadrotor;
    the controller starts trimmed for them (vehicle.hover_trim_integral).
    For tests and benchmarks.
    """
    builder = DiagramBuilder()
    plant, _ = AddFlightPlant(builder, time_step_s)
    plant.set_name("plant")
    AddSceneToPlant(plant, scene if scene is not None else scene_mod.Scene())
    quad = AddQuadrotor(builder, plant, params, motor_thrust_scales=motor_thrust_scales)
    plant.Finalize()
    trim = None
    if motor_thrust_scales is not None:
        trim = hover_trim_integral(params, gains or FlightControllerGains.for_vehicle(params),
                                   motor_thrust_scales)
    controller = AddFlightController(builder, quad, plant, params, gains, rate_hz,
                                     initial_integral=trim)
    builder.ExportInput(controller.get_setpoint_input_port(), "setpoint")
    builder.ExportOutput(plant.get_state_output_port(quad.model_instance), "drone_state")
    builder.ExportOutput(quad.motor_lag.get_output_port(), "rotor_thrust")
    diagram = builder.Build()
    diagram.set_name(f"flight_{params.name}")
    return diagram
