"""Ground effect on the rotors: the lagged rotor thrusts scaled by T_IGE / T_OGE."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from aira_drake import frames
from aira_drake.vehicle.ground_effect import (CUT_OFF_RADII, GroundSurfaces,
                                              rotor_thrust_ratios)


class GroundEffect(LeafSystem):
    """Scales each rotor's thrust by its ground-effect ratio (a disturbance the
    controller does not know about).

    .. pydrake_system::

        name: GroundEffect
        input_ports:
        - drone_state
        - rotor_thrust
        output_ports:
        - rotor_thrust_in_ground_effect
        - thrust_ratio

    drone_state: (13,) free-body state of B in W. rotor_thrust: (4,) N, the thrusts
    the motors give out of ground effect (the motor lag's output).
    rotor_thrust_in_ground_effect: (4,) N, rotor_thrust times thrust_ratio, for the
    Propeller. thrust_ratio: (4,) 1, T_IGE / T_OGE of each rotor
    (aira_drake.vehicle.ground_effect.rotor_thrust_ratios) at p_WR = p_WB + R_WB p_BR.
    """

    def __init__(self, p_BR, rotor_radius_m: float, surfaces: GroundSurfaces):
        """p_BR: (4, 3) m, rotor disc centres in B; rotor_radius_m: m; surfaces: what
        lies below the drone."""
        super().__init__()
        self._p_BR = np.asarray(p_BR, float).reshape(4, 3)
        self._radius = float(rotor_radius_m)
        self._surfaces = surfaces
        self._reach_m = 1.000001 * float(np.linalg.norm(self._p_BR, axis=1).max()) + 1e-9
        self._out_of_ground_effect_z = surfaces.highest_z_m() + CUT_OFF_RADII * self._radius
        self._state_port = self.DeclareVectorInputPort("drone_state", frames.STATE_SIZE)
        self._thrust_port = self.DeclareVectorInputPort("rotor_thrust", 4)
        self._thrust_out = self.DeclareVectorOutputPort(
            "rotor_thrust_in_ground_effect", 4, self._calc_thrust)
        self._ratio_out = self.DeclareVectorOutputPort(
            "thrust_ratio", 4, self._calc_ratio,
            prerequisites_of_calc={self._state_port.ticket()})

    def get_drone_state_input_port(self):
        return self._state_port

    def get_rotor_thrust_input_port(self):
        return self._thrust_port

    def get_rotor_thrust_output_port(self):
        return self._thrust_out

    def get_thrust_ratio_output_port(self):
        return self._ratio_out

    def _ratios(self, context) -> np.ndarray:
        x = self._state_port.Eval(context)
        # No rotor can be lower than the body's origin less the longest arm: above the
        # cut-off by that much, all are out of ground effect (most of a flight), and the
        # attitude is not needed. The margin covers the rounding of p_WB + R_WB p_BR.
        if x[frames.POSITION][2] - self._reach_m >= self._out_of_ground_effect_z:
            return np.ones(4)
        R_WB, p_WB, _, _ = frames.split_drone_state(x)
        p_WR = p_WB + self._p_BR @ R_WB.T
        return rotor_thrust_ratios(self._surfaces, self._radius, p_WR)

    def _calc_ratio(self, context, output):
        output.SetFromVector(self._ratios(context))

    def _calc_thrust(self, context, output):
        output.SetFromVector(self._ratios(context) * self._thrust_port.Eval(context))
