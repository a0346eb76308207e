"""Relay routes (lock-in receiver, scenario key ``relays``): the law flies to each relay
beacon in turn, then to the landing beacon.

Each leg is the law on one beacon's readings. Where the law, centred over a relay,
would start down (HANDOVER_PHASE) it starts afresh on the next beacon's readings
(``relay_handover``). While it searches for that beacon (SEARCH_PHASES: the yaw sweep,
turning to its maximum, the tilt sweep; 7-8 s) the drone would otherwise hover on its
velocity estimate alone and creep with the estimate's bias, a few cm/s, into the walls
of the narrow passages that relays are put in. The lock-in reads every beacon on every
photodiode at once, so the downward photodiodes keep centring on the relay just
reached while the side one searches (``held_over_relay``).
"""

import dataclasses

import numpy as np

from aira_drake.guidance.commands import Command
from aira_drake.guidance.descent import arpd_velocity_H
from aira_drake.guidance.params import GuidanceParams
from aira_drake.guidance.photodiode_law import initial_guidance_state
from aira_drake.guidance.roles import RigRoles
from aira_drake.guidance.state import GuidanceState, replaced
from aira_drake.sensing.reading_constants import ReadingConstants

# What a relay handover keeps of the law's memory: the dead-reckoned position, the
# servo's last command and the record of what the law did. The rest starts afresh; the
# next step's observation sets the held altitude, heading and reading filter as on the
# first step of an episode (state.observed).
_KEPT_AT_HANDOVER = ("history", "position_xy_m", "last_tilt_cmd_rad", "los_jumps",
                     "retries", "retry_times", "holds")

# The phase in which the law, centred over its beacon, would start down: there a relay
# beacon hands over to the next one.
HANDOVER_PHASE = "descend"

# The phases of a search, in which the law itself commands no horizontal motion.
SEARCH_PHASES = ("yaw_sweep", "face_max", "tilt_sweep")


def relay_handover(params: GuidanceParams, roles: RigRoles, reading: ReadingConstants,
                   state: GuidanceState) -> GuidanceState:
    """The state that starts the next leg of a relay route, over the relay just
    reached: the law's initial phase and memory (a fresh search on the next beacon's
    readings, whose levels have nothing to do with the last one's), keeping
    _KEPT_AT_HANDOVER."""
    fresh = initial_guidance_state(params, roles, reading)
    return replaced(fresh, **{name: getattr(state, name) for name in _KEPT_AT_HANDOVER})


def held_over_relay(params: GuidanceParams, roles: RigRoles, reading: ReadingConstants,
                    command: Command, relay_readings_v, altitude_m: float) -> Command:
    """`command` with the downward photodiodes' centring on the relay just reached
    added, while the law searches (SEARCH_PHASES); otherwise `command` itself.

    relay_readings_v: (N,) V, the rig's readings of the relay's carrier (dark added
    back, as every reading). The centring is the law's own (descent.arpd_velocity_H)
    over the fixed downward photodiodes; AIRA has two, which see the gradient along
    the line joining them only, so a yaw sweep, turning that line, centres in both
    directions and a held heading in one. A rig without two downward photodiodes
    (SPD, MPD) cannot hold and hovers as before.
    """
    if command.phase not in SEARCH_PHASES or len(roles.down) < 2:
        return command
    levels_v = np.asarray(relay_readings_v, float) - reading.dark_v
    v_xy = arpd_velocity_H(roles.rig, params, levels_v, altitude_m,
                           params.noise_floor_v(reading), roles.down)
    v_H = command.v_H.copy()
    v_H[:2] += v_xy
    return dataclasses.replace(command, v_H=v_H)
