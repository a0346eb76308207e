"""The paper-reproduction grids (``make paper`` / ``make paper-quick``) as typed config.

One :class:`PaperGrid` names, per figure of issue 6, what is swept: start points,
rigs, light sources, seeds, distances. ``scenes/paper/full.yaml`` is the full grid
(target: at most 2 hours on 2 cores), ``scenes/paper/quick.yaml`` the reduced one
(target: at most 10 minutes). Paths inside a grid file are relative to the repository
root. Which paper section each experiment reproduces is said on its class.

Nothing here runs anything; aira_drake.evaluation.paper.experiments turns the episode
experiments into sweeps and aira_drake.evaluation.paper.light computes the light-only
figures.
"""

import dataclasses
from pathlib import Path

from aira_drake.paths import REPO_ROOT
from aira_drake.scene.schema import PAPER_SOURCE_NAMES
from aira_drake.typed_yaml import SceneError, load_typed_yaml

GRID_DIR = REPO_ROOT / "scenes" / "paper"


@dataclasses.dataclass
class QuadrantGrid:
    """Start points on a square grid in one quadrant (+x, +y) of the station.

    Paper, "Drone and Light Field Simulation Environment": "Since all of the fields are
    symmetric across quadrants, we show only one quadrant (upper right)"; starts 1.1 m
    high. The paper's frame of camera sliders is 1.2 m long, hence 1.2 m.
    """

    height_m: float = 1.1  # m, start height above the floor
    max_m: float = 1.2  # m, the grid spans (max_m / n) .. max_m along x and y
    points_per_side: int = 12  # n


@dataclasses.dataclass
class LightFieldExperiment:
    """Figure 1 (paper figure "lightfield_simulation_comparison"): ArPD6 from every
    start of a quadrant, once per light source."""

    sources: list[str] = dataclasses.field(default_factory=lambda: list(PAPER_SOURCE_NAMES))
    rig: str = "arpd6"
    grid: QuadrantGrid = dataclasses.field(default_factory=QuadrantGrid)
    seeds: list[int] = dataclasses.field(default_factory=lambda: [0])
    # s; the paper's landings take 5 to 10 s: an episode still flying after 60 s has
    # climbed to an off-centre peak and counts as a timeout.
    duration_s: float = 60.0
    examples: int = 3  # example trajectories drawn per source


@dataclasses.dataclass
class NumPdExperiment:
    """Figure 2 (paper figure "simulation_num_pd_time_and_example_path"), the bulb."""

    rigs: list[str] = dataclasses.field(
        default_factory=lambda: ["arpd3", "arpd4", "arpd6", "arpd8", "arpd16"])
    grid: QuadrantGrid = dataclasses.field(default_factory=QuadrantGrid)
    seeds: list[int] = dataclasses.field(default_factory=lambda: [0])
    duration_s: float = 60.0
    examples: int = 3


@dataclasses.dataclass
class TiltSweepConfig:
    """Figure 3 (paper section "Angle of Photodiodes and Operating Range"): PD tilt
    0 (side) .. 90 deg (down) against the reading, 1 m high, several distances."""

    height_m: float = 1.0  # m, PD height above the floor
    distances_m: list[float] = dataclasses.field(
        default_factory=lambda: [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0])
    tilt_step_deg: float = 1.0
    # Fine distance grid for the best-tilt curve: step and farthest distance (m).
    best_tilt_step_m: float = 0.05
    best_tilt_max_m: float = 14.0


@dataclasses.dataclass
class YawSweepConfig:
    """Figure 4 (paper figure "sweeping_pds"): 360 deg yaw sweeps at 1.2 m of a
    side-facing (0 deg) and a downward (90 deg) PD on the MPD's front mount."""

    height_m: float = 1.2  # m, drone height
    distances_m: list[float] = dataclasses.field(
        default_factory=lambda: [0.3, 0.6, 0.9, 1.5, 3.0, 6.0])
    # Distances (m) at which direction finding from a noisy sweep is scored.
    range_distances_m: list[float] = dataclasses.field(
        default_factory=lambda: [0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.2, 1.5, 2.0, 3.0, 5.0,
                                 8.0, 12.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    samples_per_turn: int = 100  # the guidance's 4 s turn at 25 Hz (guidance.py)
    trials: int = 30  # noisy sweeps per distance
    accurate_deg: float = 10.0  # rms azimuth error that counts as "finds the direction"
    seed: int = 0


@dataclasses.dataclass
class DirectionsConfig:
    """Figure 5 (paper figure "eval_story"): estimated movement directions at 1 m."""

    height_m: float = 1.0
    extent_m: float = 1.5  # m, half-width of the square grid around the station
    points_per_side: int = 13
    rigs: list[str] = dataclasses.field(default_factory=lambda: ["arpd3", "arpd6"])
    # Camera rigs get their directions from short episodes (the first metres flown),
    # when rigs.make_rig knows them; otherwise the report says "not available".
    camera_rigs: list[str] = dataclasses.field(default_factory=lambda: ["apriltag"])
    camera_probe_s: float = 3.0  # s of flight whose displacement is the direction
    trials: int = 10  # noisy estimates per point (photodiode rigs)
    # Samples averaged per estimate: the guidance's 0.1 s reading filter at 50 Hz.
    samples_averaged: int = 5
    seed: int = 0


@dataclasses.dataclass
class LosExperiment:
    """Figure 6 (paper figure "end_to_end_eval"): landings from ground distances at
    several heights, bearings spread evenly (golden angle) per distance."""

    rigs: list[str] = dataclasses.field(
        default_factory=lambda: ["mpd", "arpd3", "arpd6", "apriltag", "aira"])
    distances_m: list[float] = dataclasses.field(
        default_factory=lambda: [0.25, 0.5, 0.75, 1.0, 1.25, 1.5])
    heights_m: list[float] = dataclasses.field(default_factory=lambda: [0.8, 1.0, 1.2])
    bearings_per_point: int = 4
    seeds: list[int] = dataclasses.field(default_factory=lambda: [0])
    duration_s: float = 90.0


@dataclasses.dataclass
class RangeExperiment:
    """Figure 7 (paper section "Line of Sight Evaluation", 3. Operating Range)."""

    rigs: list[str] = dataclasses.field(
        default_factory=lambda: ["mpd", "arpd3", "arpd6", "apriltag", "aira"])
    height_m: float = 1.0
    distances_m: list[float] = dataclasses.field(
        default_factory=lambda: [0.3, 0.6, 0.9, 1.2, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0,
                                 11.0, 13.5])
    trials: int = 5  # bearings per distance
    duration_s: float = 90.0
    # "Lands reliably": at least this fraction of the trials at a distance land on the
    # pad, and so do all nearer distances.
    reliable_fraction: float = 0.8


@dataclasses.dataclass
class NlosEnv:
    scene: str = ""  # scene file, relative to the repository root
    starts: list[str] = dataclasses.field(default_factory=list)  # named starts
    seeds: list[int] = dataclasses.field(default_factory=list)  # every start, every seed


@dataclasses.dataclass
class NlosExperiment:
    """Figure 8 (paper figure "nlos_eval"): ten AIRA runs per environment."""

    envs: list[NlosEnv] = dataclasses.field(default_factory=list)
    rig: str = "aira"
    reflection_bounces: int = 3  # NLOS needs the walls' diffuse light
    duration_s: float = 150.0
    examples_per_env: int = 2


@dataclasses.dataclass
class BeyondCase:
    """One row of the DC-against-lock-in table: a lock-in scenario and the DC one it is
    compared with, from the same named starts and seeds."""

    name: str = ""  # the row's label
    scenario: str = ""  # the lock-in scenario file, relative to the repository root
    # The DC side's scenario file; "" = the same scenario with the paper's DC chain
    # (`receiver: !Dc {}`, no target beacon, no relays).
    dc_scenario: str = ""
    starts: list[str] = dataclasses.field(default_factory=list)  # named starts
    seeds: list[int] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class BeyondExperiment:
    """Beyond the paper (issue 15): modulated beacons read by a lock-in receiver,
    side by side with the paper's DC chain, in the scenes where DC light levels break
    (full sun, a lamp beside the pad, env3, two pads); and the detection range by
    direct light at range_height_m in the hall, overcast and in full sun
    (aira_drake.evaluation.paper.beyond)."""

    cases: list[BeyondCase] = dataclasses.field(default_factory=list)
    duration_s: float = 120.0
    range_height_m: float = 1.0  # m, the photodiode's height for the detection range
    # Scenario files of the detection-range rows (lock-in ones; the DC side as in
    # BeyondCase.dc_scenario = "").
    range_scenarios: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class PaperGrid:
    name: str = "full"
    scene: str = "scenes/los_hall.yaml"  # the LOS scene, relative to the repository root
    # Diffuse reflection orders of the LOS scene in every episode experiment but NLOS
    # (which has its own): 3, as every scenario by default; 0 = the ideal direct-only
    # case. The light-only figures (tilt, yaw, directions) are free-field, direct light.
    reflection_bounces: int = 3
    workers: int = 2  # episode processes
    light_field: LightFieldExperiment = dataclasses.field(default_factory=LightFieldExperiment)
    num_pd: NumPdExperiment = dataclasses.field(default_factory=NumPdExperiment)
    tilt: TiltSweepConfig = dataclasses.field(default_factory=TiltSweepConfig)
    yaw: YawSweepConfig = dataclasses.field(default_factory=YawSweepConfig)
    directions: DirectionsConfig = dataclasses.field(default_factory=DirectionsConfig)
    los: LosExperiment = dataclasses.field(default_factory=LosExperiment)
    range: RangeExperiment = dataclasses.field(default_factory=RangeExperiment)
    nlos: NlosExperiment = dataclasses.field(default_factory=NlosExperiment)
    beyond: BeyondExperiment = dataclasses.field(default_factory=BeyondExperiment)


def repo_path(relative: str) -> Path:
    path = Path(relative)
    return path if path.is_absolute() else REPO_ROOT / path


def load_grid(path: str | Path) -> PaperGrid:
    """Reads a grid file; SceneError naming the key on bad input."""
    file = Path(path)
    grid = load_typed_yaml(file, PaperGrid)
    validate_grid(grid, file)
    return grid


def named_grid(name: str) -> Path:
    """scenes/paper/<name>.yaml (``full`` or ``quick``)."""
    return GRID_DIR / f"{name}.yaml"


def validate_grid(grid: PaperGrid, file="<grid>") -> None:
    for source in grid.light_field.sources:
        if source not in PAPER_SOURCE_NAMES:
            raise SceneError(file, "light_field.sources", f"unknown source '{source}'; "
                             "expected one of " + ", ".join(PAPER_SOURCE_NAMES))
    for key, quadrant in (("light_field.grid", grid.light_field.grid),
                          ("num_pd.grid", grid.num_pd.grid)):
        if quadrant.points_per_side < 1 or quadrant.max_m <= 0 or quadrant.height_m <= 0:
            raise SceneError(file, key, "needs points_per_side >= 1, max_m > 0, height_m > 0")
    if grid.workers < 1:
        raise SceneError(file, "workers", f"must be >= 1, got {grid.workers}")
    for key, bounces in (("reflection_bounces", grid.reflection_bounces),
                         ("nlos.reflection_bounces", grid.nlos.reflection_bounces)):
        if bounces < 0:
            raise SceneError(file, key, f"must be >= 0, got {bounces}")
    if not 0.0 < grid.range.reliable_fraction <= 1.0:
        raise SceneError(file, "range.reliable_fraction", "must lie in (0, 1]")
    for i, env in enumerate(grid.nlos.envs):
        if not repo_path(env.scene).is_file():
            raise SceneError(file, f"nlos.envs[{i}].scene", f"no such file {env.scene}")
        if not env.starts or not env.seeds:
            raise SceneError(file, f"nlos.envs[{i}]", "needs at least one start and seed")
    if not repo_path(grid.scene).is_file():
        raise SceneError(file, "scene", f"no such file {grid.scene}")
    for i, case in enumerate(grid.beyond.cases):
        for key in ("scenario", "dc_scenario"):
            path = getattr(case, key)
            if (path or key == "scenario") and not repo_path(path).is_file():
                raise SceneError(file, f"beyond.cases[{i}].{key}", f"no such file {path!r}")
        if not case.name or not case.starts or not case.seeds:
            raise SceneError(file, f"beyond.cases[{i}]", "needs a name, starts and seeds")
    for i, path in enumerate(grid.beyond.range_scenarios):
        if not repo_path(path).is_file():
            raise SceneError(file, f"beyond.range_scenarios[{i}]", f"no such file {path!r}")
