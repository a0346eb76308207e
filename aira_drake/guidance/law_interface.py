"""What an episode reads of a guidance law, the same for the photodiode and camera laws.

Each law's system (systems/guidance/guidance.py, apriltag_guidance.py) has a
``phase_names`` attribute (what its phase port indexes) and a ``law_report(context)``
method returning a GuidanceReport; ``law_phase_names`` gives the same names from a
rig's law, for code that holds no system (plotting a logged episode).
"""

import dataclasses

from aira_drake.guidance.apriltag_law import APRILTAG_PHASES
from aira_drake.guidance.state import PHASES


@dataclasses.dataclass(frozen=True)
class GuidanceReport:
    """What the law did besides flying, for the episode's record; empty for a law that
    does none of it (the camera law)."""

    los_jumps_s: tuple = ()  # s, line-of-sight jumps that stopped an advance
    retries_s: tuple = ()  # s, searches started over
    holds: tuple = ()  # ((t_s, reason), ...), every hold for a sensor that looked broken
    abort_reason: str = ""  # why the law gave up, "" when it did not


def law_phase_names(law: str) -> tuple[str, ...]:
    """The phases of the law `law` (aira_drake.guidance.rigs.LAWS), in index order."""
    return APRILTAG_PHASES if law == "apriltag" else PHASES
