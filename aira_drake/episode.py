"""Episode outcomes and results as plain records (one per `land.py` run or sweep row).

Everything here is a pure function of logged data, so it is tested without Drake.
"""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

# The outcomes an episode can end in. Exceptions are bugs, never outcomes.
OUTCOMES = (
    "landed",  # came to rest on the landing pad
    "off_pad",  # came to rest on a surface, but not on the pad (an honest miss)
    "timeout",  # still flying when the scenario's duration ran out
    "lost",  # guidance found no signal above the noise floor and gave up
)


@dataclasses.dataclass
class EpisodeResult:
    """One episode, as written to JSON. Times in s, distances in m."""

    outcome: str
    landing_error_m: float | None  # horizontal distance from the pad centre at touchdown
    landing_time_s: float | None  # simulated time from start to touchdown
    sim_time_s: float  # simulated time when the episode ended
    wall_time_s: float  # wall-clock time of the simulation loop alone
    setup_time_s: float  # wall-clock time to build the diagram and context
    phases: list  # [[t, phase], ...] at every phase change
    final_position_m: list  # p_WB at the end
    start_position_m: list
    scene: str
    rig: str
    vehicle: str
    seed: int

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def summary_line(self) -> str:
        err = "n/a" if self.landing_error_m is None else f"{100 * self.landing_error_m:.1f} cm"
        when = "n/a" if self.landing_time_s is None else f"{self.landing_time_s:.1f} s"
        return (f"{self.outcome}: rig={self.rig} start={_fmt(self.start_position_m)} "
                f"error={err} time={when} sim={self.sim_time_s:.1f} s "
                f"wall={self.wall_time_s:.2f} s ({self.real_time_factor:.0f}x real time)")

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), indent=2)

    def write_json(self, path: str | Path) -> None:
        Path(path).write_text(self.to_json() + "\n")


def _fmt(p) -> str:
    return "[" + ", ".join(f"{v:.2f}" for v in p) + "]"


def phase_changes(times_s: np.ndarray, phase_indices: np.ndarray, phase_names) -> list:
    """[[t, name], ...] at the first sample and wherever the phase index changes."""
    changes = []
    last = None
    for t, k in zip(np.asarray(times_s), np.asarray(phase_indices).astype(int)):
        if k != last:
            changes.append([float(t), phase_names[k]])
            last = k
    return changes


def on_pad(p_W, station) -> bool:
    """Whether the horizontal position lies over the station's glass sheet."""
    if station is None:
        return False
    yaw = math.radians(station.yaw_deg)
    dx = float(p_W[0]) - station.position[0]
    dy = float(p_W[1]) - station.position[1]
    c, s = math.cos(yaw), math.sin(yaw)
    return (abs(c * dx + s * dy) <= 0.5 * station.pad_size[0]
            and abs(-s * dx + c * dy) <= 0.5 * station.pad_size[1])


def classify_outcome(*, touched_down: bool, p_touchdown_W, station, lost: bool) -> str:
    """The outcome of an episode that has ended (touchdown, loss, or time running out)."""
    if touched_down:
        return "landed" if on_pad(p_touchdown_W, station) else "off_pad"
    if lost:
        return "lost"
    return "timeout"


def landing_error_m(p_touchdown_W, station) -> float:
    """Horizontal distance from the pad centre (or the world origin without a station)."""
    centre = np.zeros(2) if station is None else np.asarray(station.position[:2], float)
    return float(np.linalg.norm(np.asarray(p_touchdown_W[:2], float) - centre))
