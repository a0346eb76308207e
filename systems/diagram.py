"""The landing Diagram: quadrotor, bulb, light transport, sensors, servo and guidance."""

import dataclasses
from typing import NamedTuple

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, LogVectorOutput, RandomSource

from aira_drake.vehicle import air_turbulence
from aira_drake.vehicle import disturbances as disturbances_lib
from aira_drake.light import emitters as emitters_lib
from aira_drake import faults as faults_lib
from aira_drake.sensing import altimeter
from aira_drake.sensing import pd_mismatch
from aira_drake.sensing import photodiode
from aira_drake.sensing.lockin import carriers as lockin_carriers
from aira_drake.sensing.reading_constants import reading_constants
from aira_drake.sensing.receiver import Receiver
from aira_drake.guidance import rigs
from aira_drake.vehicle import airframe as vehicle
from aira_drake.vehicle.ground_effect import GroundSurfaces
from aira_drake.vehicle.control import FlightControllerGains, hover_trim_integral
from aira_drake.light.daylight import Daylight
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.light.reflections.model import default_cache_dir
from aira_drake.light.scene_reflections import scene_reflections
from aira_drake.scenario import (Scenario, load_scenario_scene, resolved_start,
                                 uses_lockin, validate_faults, validate_scenario)
from aira_drake.scene.schema import RoomReflectance
from aira_drake.typed_yaml import SceneError
from systems.light.altimeter import AltimeterStrayLight
from systems.light.bulb import Bulb
from systems.guidance.faults import EmitterFaults, IrradianceFaults, ReadingFaults, ServoFaultGate
from systems.plant.air_turbulence import AirTurbulence
from systems.plant.flight_controller import AddFlightController
from systems.guidance.guidance import Guidance
from systems.light.light_transport import LightTransport
from systems.sensors.lockin_receiver import AddLockInReadings, lockin_setup
from systems.sensors.photodiode_array import PhotodiodeArray
from systems.plant.quadrotor import AddFlightPlant, AddQuadrotor
from systems.sensors.reading_filter import ReadingFilter
from systems.plant.scene_plant import AddSceneToPlant
from systems.sensors.servo import TiltServo
from systems.plant.state_estimator import VelocityDriftEstimator
from systems.plant.wind import AddWindToQuadrotor

# Names of the subsystems, for diagram.GetSubsystemByName.
PLANT = "plant"
BULB = "bulb"
TRANSPORT = "light_transport"
PHOTODIODES = "photodiodes"
NOISE = "photodiode_noise"
SERVO = "tilt_servo"
GUIDANCE = "guidance"
CONTROLLER = "flight_controller"
OPENING_MARKER = "opening_marker"  # with Meshcat only
ALTIMETER = "altimeter_stray_light"
READING_FILTER = "reading_filter"
LOCKIN = "lockin_receiver"  # with receiver: !LockIn, in place of PHOTODIODES and NOISE
LOCKIN_NOISE = "lockin_noise"
SERVO_JITTER = "servo_jitter"
ESTIMATOR = "state_estimator"
ESTIMATOR_NOISE = "velocity_drift_noise"
WIND = "wind"  # only with wind, gusts or turbulence
TURBULENCE = "air_turbulence"  # only with disturbances.turbulence_rms_m_s > 0
GROUND_EFFECT = "drone_ground_effect"  # only with disturbances.ground_effect
# Fault stages, only when the scenario schedules a fault of their kind.
EMITTER_FAULTS = "emitter_faults"
IRRADIANCE_FAULTS = "irradiance_faults"
READING_FAULTS = "reading_faults"
SERVO_FAULTS = "servo_faults"
# Loggers, sampled at the guidance rate.
LOG_STATE = "log_drone_state"
LOG_READINGS = "log_readings"  # raw ADC readings (altimeter bursts included)
LOG_FILTERED_READINGS = "log_filtered_readings"  # what the guidance reads
LOG_PHASE = "log_phase"
LOG_TILT = "log_tilt"
# Seeds the episode's sensor constants (board mismatch, its calibration, the altimeter's
# phase) together with scenario.seed: a stream apart from the Drake noise sources.
SENSOR_DRAW_STREAM = 5


def floor_of(scene) -> tuple[float, float]:
    """(floor height m, floor reflectance) below the drone: the room's, or z = 0 with
    the default floor reflectance in a scene without a room."""
    if scene.room is None:
        return 0.0, RoomReflectance().floor
    return float(scene.room.min[2]), float(scene.room.reflectance.floor)


def _AddTurbulence(builder, scenario: Scenario):
    """The turbulent wind's output port (AirTurbulence, its draws from scenario.seed),
    or None in still air."""
    d = scenario.disturbances
    if not disturbances_lib.has_turbulence(d):
        return None
    period = d.turbulence_update_period_s
    turbulence = builder.AddSystem(AirTurbulence(
        air_turbulence.turbulence_rms_per_axis_m_s(d), d.turbulence_time_s, period,
        air_turbulence.turbulence_normals(scenario.seed, AirTurbulence.num_steps_for(
            scenario.duration_s, period))))
    turbulence.set_name(TURBULENCE)
    return turbulence.get_turbulent_wind_output_port()


def MakeLandingDiagram(scenario: Scenario, meshcat=None, *, scene=None, geometry=None,
                       reflections=None):
    """Builds the closed-loop landing Diagram for `scenario` (not mutated).

    `scene`, `geometry` and `reflections` (a ReflectionModel) may be passed when the
    caller already built them (a sweep reuses them); otherwise they are loaded from
    scenario.scene_file, the reflections only when scenario.reflection_bounces > 0.
    With a Meshcat instance, the room, pad, drone, photodiodes, trajectory, phase and
    readings are drawn (systems.viz.visualization).
    """
    validate_scenario(scenario)
    scene = scene if scene is not None else load_scenario_scene(scenario)
    geometry = geometry if geometry is not None else SceneGeometry.from_scene(scene)
    rig = rigs.resolve_rig(scenario.rig)
    emitters = emitters_lib.emitters_from_scene(scene)
    if not emitters and rig.law != "apriltag":
        raise SceneError(scenario.scene_file, "emitters", "the scene has no emitters to "
                         "land on")
    validate_faults(scenario, num_emitters=len(emitters))

    builder = DiagramBuilder()
    plant, scene_graph, quad, controller, drone_state, estimated_state = _AddVehicle(
        builder, scenario, scene, with_apriltag=rig.law == "apriltag")

    if rig.law == "apriltag":  # the camera baseline: no bulb, no photodiodes
        from systems.guidance.apriltag_branch import AddAprilTagBranch

        AddAprilTagBranch(builder, scenario, scene, plant, scene_graph, quad, controller,
                          guidance_name=GUIDANCE, meshcat=meshcat, log_names={
                              "state": LOG_STATE, "readings": LOG_READINGS,
                              "phase": LOG_PHASE})
        diagram = builder.Build()
        diagram.set_name("apriltag_landing")
        return diagram

    bulb = builder.AddSystem(Bulb([scenario.bulb_power_scale * e.radiant_power_w
                                   for e in emitters]))
    bulb.set_name(BULB)
    if reflections is None and scenario.reflection_bounces > 0:
        reflections = scene_reflections(
            geometry, emitters, scenario.reflection_bounces, cache_dir=default_cache_dir())
    transport = builder.AddSystem(LightTransport(
        geometry, emitters, rig, Receiver.for_scenario(scenario, scene), reflections,
        daylight=None if scene.ambient is None else Daylight.for_scenario(scene.ambient,
                                                                          scenario)))
    transport.set_name(TRANSPORT)
    num_pd = len(rig.mounts)
    draws = np.random.default_rng([scenario.seed, SENSOR_DRAW_STREAM])
    altimeter_params = altimeter.with_drawn_phase(scenario.altimeter, draws)
    board = board_estimate = pd_mismatch.PdMismatch.ideal(num_pd)
    if scenario.pd_mismatch.enabled:  # an ideal board needs no calibration
        board = pd_mismatch.draw_mismatch(num_pd, scenario.pd_mismatch, draws)
        board_estimate = pd_mismatch.calibrate(board, scenario.photodiode, scenario.adc,
                                               scenario.calibration, draws)
    lockin = uses_lockin(scenario)
    modulations, route = [], []  # the beacons and the relay route, lock-in only
    if lockin:  # the beacons' carriers, demodulated (AddLockInReadings below)
        modulations, target, reading, route = lockin_setup(scenario, scene)
    else:
        pds = builder.AddSystem(PhotodiodeArray(num_pd, scenario.photodiode, scenario.adc,
                                                board))
        pds.set_name(PHOTODIODES)
        noise = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, num_pd,
                                               1.0 / scenario.adc.sample_rate_hz))
        noise.set_name(NOISE)
        # What a reading means (dark output, noise, ADC step, saturation), from the same
        # photodiode and ADC as the PhotodiodeArray: the guidance and the filter assume it.
        reading = dataclasses.replace(reading_constants(scenario.photodiode, scenario.adc),
                                      latency_s=reading_latency_s(scenario))
    servo = builder.AddSystem(TiltServo(scenario.servo))
    servo.set_name(SERVO)
    guide = builder.AddSystem(Guidance(
        rig, scenario.guidance, scenario.guidance_rate_hz, scene, reading,
        route_channels=route or None,
        num_channels=len(lockin_carriers(modulations)) if route else 1))
    guide.set_name(GUIDANCE)

    jitter = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, 1,
                                            1.0 / scenario.servo.update_rate_hz))
    jitter.set_name(SERVO_JITTER)

    builder.Connect(bulb.get_radiant_power_output_port(),
                    transport.get_radiant_power_input_port())
    builder.Connect(drone_state, transport.get_drone_state_input_port())
    builder.Connect(servo.get_tilt_output_port(), transport.get_tilt_input_port())
    # The altimeter's stray light joins the bulb's only when its bursts are modelled
    # (left out otherwise: it would add zeros every sample).
    light = transport.get_irradiance_output_port()
    stray = None
    if scenario.altimeter.enabled:
        stray = builder.AddSystem(AltimeterStrayLight(
            rig, altimeter_params, scenario.adc, scenario.photodiode, scenario.filters,
            *floor_of(scene), filter_angle_shift=scenario.filter_angle_shift,
            package_window=scenario.package_window))
        stray.set_name(ALTIMETER)
        builder.Connect(drone_state, stray.get_drone_state_input_port())
        builder.Connect(servo.get_tilt_output_port(), stray.get_tilt_input_port())
    if stray is not None and not lockin:
        light_sum = builder.AddSystem(Adder(2, num_pd))
        builder.Connect(light, light_sum.get_input_port(0))
        builder.Connect(stray.get_stray_irradiance_output_port(), light_sum.get_input_port(1))
        light = light_sum.get_output_port()
    if lockin:
        receiver = AddLockInReadings(
            builder, scenario, modulations, target, transport, num_pd,
            {"receiver": LOCKIN, "noise": LOCKIN_NOISE},
            burst_port=None if stray is None else stray.get_burst_irradiance_output_port(),
            altimeter_params=altimeter_params)
        readings = receiver.get_readings_output_port()
    else:
        readings = pds.get_readings_output_port()
    irradiance, raw_readings, tilt_command = _AddFaultStages(
        builder, scenario, bulb, servo, len(emitters), num_pd, light,
        readings, guide.get_tilt_command_output_port())
    readings_port = raw_readings
    if not lockin:
        builder.Connect(irradiance, pds.get_irradiance_input_port())
        builder.Connect(noise.get_output_port(0), pds.get_noise_input_port())
    # Guidance reads the filtered, calibrated readings; with the filter off and an ideal
    # board that stage is the identity, and it is left out (it costs ~5 % of an episode).
    # The lock-in needs no burst filter: it rejects the bursts itself.
    if not lockin and (scenario.reading_filter.enabled or scenario.pd_mismatch.enabled):
        reading_filter = builder.AddSystem(ReadingFilter(
            num_pd, scenario.reading_filter, scenario.adc.sample_rate_hz, reading,
            board_estimate))
        reading_filter.set_name(READING_FILTER)
        builder.Connect(raw_readings, reading_filter.get_raw_readings_input_port())
        readings_port = reading_filter.get_readings_output_port()
    builder.Connect(receiver.get_all_readings_output_port() if route else readings_port,
                    guide.get_readings_input_port())
    builder.Connect(jitter.get_output_port(0), servo.get_jitter_noise_input_port())
    builder.Connect(servo.get_tilt_estimate_output_port(), guide.get_tilt_input_port())
    builder.Connect(estimated_state, guide.get_drone_state_input_port())
    builder.Connect(tilt_command, servo.get_command_input_port())
    builder.Connect(guide.get_setpoint_output_port(), controller.get_setpoint_input_port())

    log_period = 1.0 / scenario.guidance_rate_hz
    for port, name in ((drone_state, LOG_STATE),
                       (raw_readings, LOG_READINGS),
                       (readings_port, LOG_FILTERED_READINGS),
                       (guide.get_phase_output_port(), LOG_PHASE),
                       (servo.get_tilt_output_port(), LOG_TILT)):
        LogVectorOutput(port, builder, log_period).set_name(name)

    if meshcat is not None:
        from systems.viz.visualization import AddLandingVisualization

        p_BP, _ = rigs.photodiode_frames_B(rig, 0.0)
        AddLandingVisualization(
            builder, meshcat, scene_graph=scene_graph, plant=plant, drone_body=quad.body,
            scene=scene, photodiode_positions_B=p_BP,
            photodiode_normals_B_fn=lambda tilt: rigs.photodiode_frames_B(rig, tilt)[1],
            readings_port=raw_readings,
            tilt_port=servo.get_tilt_output_port(),
            phase_port=guide.get_phase_output_port(),
            phase_names=list(guide.phase_names),
            full_scale_v=photodiode.saturation_voltage(scenario.photodiode),
            p_start_W=resolved_start(scenario, scene)[0])
        from systems.viz.opening_marker import OpeningMarker

        marker = builder.AddSystem(OpeningMarker(meshcat, geometry,
                                                 [e.p_WS for e in emitters]))
        marker.set_name(OPENING_MARKER)
        builder.Connect(drone_state, marker.get_drone_state_input_port())
        builder.Connect(guide.get_setpoint_output_port(), marker.get_setpoint_input_port())
        if reflections is not None and scene.room is not None:
            from systems.viz.light_display import ShowReflectedLight

            ShowReflectedLight(meshcat, scene, reflections,
                               height_m=float(resolved_start(scenario, scene)[0][2]))

    diagram = builder.Build()
    diagram.set_name("aira_landing")
    return diagram


class VehicleParts(NamedTuple):
    """The vehicle's part of a Diagram being built (_AddVehicle)."""

    plant: object  # MultibodyPlant, finalised
    scene_graph: object
    quad: object  # systems.plant.quadrotor.QuadrotorHandles
    controller: object  # FlightController, its setpoint input unconnected
    drone_state: object  # output port, the true free-body state
    estimated_state: object  # output port, what the controller and guidance know


def _AddVehicle(builder, scenario: Scenario, scene, *, with_apriltag: bool = False
                ) -> VehicleParts:
    """The scenario's vehicle with its imperfections: plant and room, propellers, motor
    lag and mismatch, ground effect, wind and turbulence, the drifting velocity
    estimate, and the flight controller fed by that estimate."""
    faults = scenario.faults
    disturbances = scenario.disturbances
    params = vehicle.resolve_vehicle(scenario.vehicle)
    plant, scene_graph = AddFlightPlant(builder, scenario.plant_time_step_s)
    plant.set_name(PLANT)
    AddSceneToPlant(plant, scene)
    if with_apriltag and scene.station is not None:
        from systems.sensors.apriltag_camera import AddAprilTagToPlant

        AddAprilTagToPlant(plant, scene.station)
    motor_scales = disturbances_lib.motor_thrust_scales(disturbances.motor_thrust_spread,
                                                        scenario.seed)
    ground = (GroundSurfaces.from_station(floor_of(scene)[0], scene.station)
              if disturbances.ground_effect else None)
    quad = AddQuadrotor(builder, plant, params, motor_thrust_scales=motor_scales,
                        ground_surfaces=ground)
    plant.Finalize()
    drone_state = plant.get_state_output_port(quad.model_instance)
    gusts = disturbances.gusts + faults_lib.gusts_of(faults)
    if gusts or disturbances_lib.has_wind(disturbances):
        AddWindToQuadrotor(builder, plant, quad, disturbances.steady_wind_m_s, gusts,
                           _AddTurbulence(builder, scenario)).set_name(WIND)
    # The drone's own estimate (drifting velocity) feeds its controller and guidance;
    # without drift it is the true state.
    estimated_state = drone_state
    if disturbances.velocity_drift_m_s_sqrt_s > 0.0:
        estimator = builder.AddSystem(VelocityDriftEstimator(
            disturbances.velocity_drift_m_s_sqrt_s, disturbances.drift_update_period_s))
        estimator.set_name(ESTIMATOR)
        drift_noise = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, 2,
                                                     disturbances.drift_update_period_s))
        drift_noise.set_name(ESTIMATOR_NOISE)
        builder.Connect(drone_state, estimator.get_drone_state_input_port())
        builder.Connect(drift_noise.get_output_port(0), estimator.get_noise_input_port())
        estimated_state = estimator.get_estimated_state_output_port()
    controller = AddFlightController(builder, quad, plant, params,
                                     rate_hz=scenario.controller_rate_hz,
                                     drone_state_port=estimated_state,
                                     initial_integral=hover_trim_integral(
                                         params, FlightControllerGains.for_vehicle(
                                             params), motor_scales))
    controller.set_name(CONTROLLER)
    return VehicleParts(plant, scene_graph, quad, controller, drone_state, estimated_state)


def MakeVehicleDiagram(scenario: Scenario, *, scene=None):
    """The scenario's vehicle alone (_AddVehicle): no light, sensors or guidance.

    Exported ports: input "setpoint" (4) as FlightController's; output "drone_state"
    (13). For benchmarks: the cost of the vehicle an episode flies.
    """
    validate_scenario(scenario)
    scene = scene if scene is not None else load_scenario_scene(scenario)
    builder = DiagramBuilder()
    parts = _AddVehicle(builder, scenario, scene)
    builder.ExportInput(parts.controller.get_setpoint_input_port(), "setpoint")
    builder.ExportOutput(parts.drone_state, "drone_state")
    diagram = builder.Build()
    diagram.set_name("vehicle")
    return diagram


def reading_latency_s(scenario: Scenario) -> float:
    """s, the age of the light in the readings the guidance gets. Drake's discrete
    updates at one instant all read the state from before it, so the Guidance's update
    reads the PhotodiodeArray's sample of one ADC period before (its readings are
    discrete state); the ReadingFilter's output follows its input at once (direct
    feedthrough) and adds only its delay_samples."""
    samples = 1
    if scenario.reading_filter.enabled:
        samples += scenario.reading_filter.delay_samples
    return samples / scenario.adc.sample_rate_hz


def _AddFaultStages(builder, scenario: Scenario, bulb, servo, num_emitters: int,
                    num_pd: int, irradiance, readings, tilt_command):
    """Inserts the fault stages the scenario's faults need; returns the (irradiance,
    readings, tilt command) ports to use downstream (the given ones when untouched)."""
    faults = scenario.faults
    if faults_lib.affects_emitters(faults):
        switch = builder.AddSystem(EmitterFaults(faults, num_emitters))
        switch.set_name(EMITTER_FAULTS)
        builder.Connect(switch.get_switch_output_port(), bulb.get_switch_input_port())
    if any(isinstance(f, faults_lib.PhotodiodeDead) for f in faults):
        dead = builder.AddSystem(IrradianceFaults(faults, num_pd))
        dead.set_name(IRRADIANCE_FAULTS)
        builder.Connect(irradiance, dead.get_irradiance_input_port())
        irradiance = dead.get_irradiance_output_port()
    if any(isinstance(f, faults_lib.PhotodiodeStuck) for f in faults):
        dark = [scenario.photodiode.dark_output_v] * num_pd
        stuck = builder.AddSystem(ReadingFaults(faults, num_pd, scenario.adc.sample_rate_hz,
                                                dark))
        stuck.set_name(READING_FAULTS)
        builder.Connect(readings, stuck.get_readings_input_port())
        readings = stuck.get_readings_output_port()
    if any(isinstance(f, faults_lib.ServoStuck) for f in faults):
        gate = builder.AddSystem(ServoFaultGate(faults))
        gate.set_name(SERVO_FAULTS)
        builder.Connect(tilt_command, gate.get_command_input_port())
        builder.Connect(servo.get_tilt_output_port(), gate.get_tilt_input_port())
        tilt_command = gate.get_command_output_port()
    return irradiance, readings, tilt_command
