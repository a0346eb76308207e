"""The GroundEffect system alone (FixValue / Eval), and in the quadrotor's wiring."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from aira_drake import frames
from aira_drake.scene.schema import Station
from aira_drake.vehicle.airframe import hover_thrust_per_rotor_n, vehicle_params
from aira_drake.vehicle.ground_effect import GroundSurfaces, thrust_ratio_in_ground_effect
from systems.plant.ground_effect import GroundEffect
from systems.plant.quadrotor import (AddFlightPlant, AddQuadrotor, ConnectQuadrotorToPlant,
                                     rotor_hubs_B)

PALM = vehicle_params("palm")
R = 0.5 * PALM.propeller_diameter_m  # m
FLOOR = GroundSurfaces(floor_z_m=0.0)


def drone_state(p_WB, rpy=(0.0, 0.0, 0.0)):
    x = np.zeros(frames.STATE_SIZE)
    x[frames.QUATERNION_WXYZ] = RollPitchYaw(*rpy).ToQuaternion().wxyz()
    x[frames.POSITION] = p_WB
    return x


def evaluate(system, x, thrust):
    context = system.CreateDefaultContext()
    system.get_drone_state_input_port().FixValue(context, x)
    system.get_rotor_thrust_input_port().FixValue(context, thrust)
    return (system.get_rotor_thrust_output_port().Eval(context),
            system.get_thrust_ratio_output_port().Eval(context))


def test_a_level_drone_low_over_the_floor_gets_the_closed_form_on_every_rotor():
    p_BR = rotor_hubs_B(PALM)
    system = GroundEffect(p_BR, R, FLOOR)
    z_B = 0.021  # m, resting on its feet
    thrust = np.array([0.10, 0.11, 0.12, 0.13])
    out, ratio = evaluate(system, drone_state([0.3, -0.2, z_B]), thrust)
    expected = thrust_ratio_in_ground_effect(R, z_B + p_BR[0, 2])
    assert expected > 1.02
    np.testing.assert_allclose(ratio, expected)
    np.testing.assert_allclose(out, expected * thrust)


def test_high_up_the_thrust_passes_unchanged():
    out, ratio = evaluate(GroundEffect(rotor_hubs_B(PALM), R, FLOOR),
                          drone_state([0.0, 0.0, 1.0]), np.full(4, 0.11))
    np.testing.assert_array_equal(ratio, 1.0)
    np.testing.assert_array_equal(out, 0.11)



def test_the_shortcut_above_the_cut_off_gives_what_the_rotors_own_heights_give():
    """GroundEffect skips the attitude when the body is high enough that no rotor can be
    in ground effect; around that height, at any attitude, its ratios are exactly those
    of the rotors' own positions."""
    from aira_drake.vehicle.ground_effect import CUT_OFF_RADII, rotor_thrust_ratios

    p_BR = rotor_hubs_B(PALM)
    system = GroundEffect(p_BR, R, FLOOR)
    reach = np.linalg.norm(p_BR, axis=1).max()
    rng = np.random.default_rng(4)
    for _ in range(200):
        z_B = CUT_OFF_RADII * R + reach * rng.uniform(-1.5, 1.5)
        rpy = rng.uniform(-1.2, 1.2, 3)
        x = drone_state([0.1, 0.2, z_B], rpy)
        _, ratio = evaluate(system, x, np.ones(4))
        R_WB, p_WB, _, _ = frames.split_drone_state(x)
        expected = rotor_thrust_ratios(FLOOR, R, p_WB + p_BR @ R_WB.T)
        assert ratio.tobytes() == np.asarray(expected, float).tobytes()

def test_rolled_the_lower_rotors_lift_more():
    system = GroundEffect(rotor_hubs_B(PALM), R, FLOOR)
    # Roll +x by 0.3 rad: +y (left) rotors 1 and 2 rise, the right ones 0 and 3 sink.
    _, ratio = evaluate(system, drone_state([0.0, 0.0, 0.04], (0.3, 0.0, 0.0)), np.ones(4))
    assert ratio[0] > ratio[2] and ratio[3] > ratio[1]


def test_over_the_pad_the_pad_top_counts_not_the_floor():
    surfaces = GroundSurfaces.from_station(0.0, Station(position=[0.0, 0.0, 0.10]))
    system = GroundEffect(rotor_hubs_B(PALM), R, surfaces)
    _, on_pad = evaluate(system, drone_state([0.0, 0.0, 0.121]), np.ones(4))
    _, beside = evaluate(system, drone_state([1.0, 0.0, 0.121]), np.ones(4))
    assert np.all(on_pad > 1.02) and np.all(beside == 1.0)


@pytest.mark.parametrize("with_ground_effect", [False, True])
def test_add_quadrotor_puts_it_between_the_motor_lag_and_the_propellers(with_ground_effect):
    builder = DiagramBuilder()
    plant, _ = AddFlightPlant(builder)
    quad = AddQuadrotor(builder, plant, PALM,
                        ground_surfaces=FLOOR if with_ground_effect else None)
    plant.Finalize()
    ConnectQuadrotorToPlant(builder, plant, quad)
    builder.ExportInput(quad.rotor_command_input, "rotor_command")
    forces = builder.ExportOutput(quad.propellers.get_spatial_forces_output_port(), "forces")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    z_B = 0.021  # m, resting on its feet
    plant.SetFreeBodyPose(plant_context, quad.body, RigidTransform([0.0, 0.0, z_B]))
    hover = hover_thrust_per_rotor_n(PALM)
    diagram.get_input_port(0).FixValue(context, np.full(4, hover))
    f_z = sum(f.F_Bq_W.translational()[2] for f in diagram.get_output_port(forces).Eval(context))
    ratio = thrust_ratio_in_ground_effect(R, z_B + rotor_hubs_B(PALM)[0, 2])
    assert (quad.ground_effect is not None) == with_ground_effect
    assert f_z == pytest.approx(4 * hover * (ratio if with_ground_effect else 1.0), rel=1e-9)
