"""Sweeps as data: a grid of landing episodes, expanded into one spec per episode.

A :class:`SweepSpec` (typed YAML, examples in ``scenes/sweeps/``) names a base scenario
and the axes of the grid: scenes, light sources, rigs, vehicles, starts, start yaws and
the replicates per grid point. :func:`expand` turns it into one :class:`EpisodeSpec`
per grid point and replicate, each with a stable ``key`` and a seed that depends on the
episode's parameters alone, so an episode's result does not depend on the order, the
worker count or which other episodes are in the grid.

The seed of a replicate is either derived from the sweep seed and the parameters
(``seeds: N``), or given (``episode_seeds: [...]``, as the paper grids name theirs).

Nothing here runs an episode: systems.run.batch does, appending each to a results file
(aira_drake.evaluation.results).
"""

import dataclasses
import hashlib
import json
import math
from pathlib import Path

from aira_drake.guidance import rigs
from aira_drake.light.reflections.settings import (
    TRANSPORT_VERSION as REFLECTION_TRANSPORT_VERSION)
from aira_drake.scenario import (Scenario, load_scenario, resolved_start, seed_problem,
                                 validate_scenario)
from aira_drake.scene.loading import load_scene
from aira_drake.scene.placement import start_pose
from aira_drake.scene.schema import PAPER_SOURCE_NAMES
from aira_drake.typed_yaml import SceneError, is_yaml_file, load_typed_yaml
from aira_drake.vehicle import airframe as vehicle

# The Scenario fields the axes set; the rest of the base scenario applies to every episode.
_AXIS_FIELDS = ("scene_file", "vehicle", "rig", "start", "start_yaw_deg", "start_name", "seed")


@dataclasses.dataclass
class SweepSpec:
    """A grid of episodes. An empty axis takes the base scenario's value; paths in a
    file are relative to it."""

    scenario_file: str = ""  # base scenario file; "" = the inline `scenario` or defaults
    scenario: Scenario | None = None  # inline base scenario (not with scenario_file)
    scenes: list[str] = dataclasses.field(default_factory=list)  # scene files
    # aira_drake.scene.schema.PAPER_SOURCE_NAMES: the pattern of each scene's landing
    # light (aira_drake.scene.light_sources); empty = the scene's own emitters.
    light_sources: list[str] = dataclasses.field(default_factory=list)
    # Rig and vehicle names (aira_drake.guidance.rigs, palm | mini2) or files (.yaml,
    # relative to the sweep file).
    rigs: list[str] = dataclasses.field(default_factory=list)
    vehicles: list[str] = dataclasses.field(default_factory=list)
    starts: list[list[float]] = dataclasses.field(default_factory=list)  # [x, y, z], m
    # Named starts of the scenes (each scene must have every name); with `starts`, the
    # start axis is both lists together.
    start_names: list[str] = dataclasses.field(default_factory=list)
    all_named_starts: bool = False  # true: every named start of each scene joins the axis
    # deg; empty: the base yaw for coordinate starts, the scene's yaw for named ones.
    start_yaws_deg: list[float] = dataclasses.field(default_factory=list)
    seeds: int = 1  # replicates per grid point (raise it later: only the new ones run)
    sweep_seed: int = 0  # with the parameters, determines every episode's seed
    # Seeds used as they are, one replicate each, instead of `seeds` derived ones (an
    # experiment that names its seeds, such as the paper grids').
    episode_seeds: list[int] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class EpisodeSpec:
    """One episode of a sweep: its key, its labels and its full scenario."""

    key: str  # unique in the sweep and stable across runs of the same spec
    scenario: Scenario  # explicit start (start_name ""), the episode's seed
    scene: str  # scene file name
    light_source: str  # "" = the scene's own emitters
    start_name: str  # "" for a start given as coordinates
    replicate: int
    rig: str  # the rig's label in keys and results (axis_label)
    vehicle: str  # the vehicle's label

    def parameter_columns(self) -> dict:
        """The results file's PARAMETER_COLUMNS of this episode."""
        s = self.scenario
        return {
            "key": self.key, "scene": self.scene, "light_source": self.light_source,
            "rig": self.rig, "vehicle": self.vehicle, "start_name": self.start_name,
            "start_x_m": s.start[0], "start_y_m": s.start[1], "start_z_m": s.start[2],
            "start_yaw_deg": s.start_yaw_deg, "replicate": self.replicate, "seed": s.seed,
            "duration_s": s.duration_s, "reflection_bounces": s.reflection_bounces,
        }


def load_sweep_spec(path: str | Path) -> SweepSpec:
    """Reads a sweep file; its paths (and the base scenario's scene) become absolute."""
    file = Path(path)
    spec = load_typed_yaml(file, SweepSpec)
    base_dir = file.resolve().parent
    if spec.scenario_file and spec.scenario is not None:
        raise SceneError(file, "scenario", "give scenario_file or scenario, not both")
    if spec.scenario_file:
        spec.scenario_file = str(base_dir / spec.scenario_file)
    elif spec.scenario is not None:
        spec.scenario.scene_file = str(base_dir / spec.scenario.scene_file)
    spec.scenes = [str(base_dir / s) for s in spec.scenes]
    spec.rigs = [str(base_dir / r) if is_yaml_file(r) else r for r in spec.rigs]
    spec.vehicles = [str(base_dir / v) if is_yaml_file(v) else v for v in spec.vehicles]
    if spec.scenario is not None:
        for field in ("rig", "vehicle"):
            value = getattr(spec.scenario, field)
            if isinstance(value, str) and is_yaml_file(value):
                setattr(spec.scenario, field, str(base_dir / value))
    return spec


def base_scenario(spec: SweepSpec, source="<sweep>") -> Scenario:
    if spec.scenario_file and spec.scenario is not None:
        raise SceneError(source, "scenario", "give scenario_file or scenario, not both")
    if spec.scenario_file:
        return load_scenario(spec.scenario_file)
    base = dataclasses.replace(spec.scenario) if spec.scenario is not None else Scenario()
    try:
        validate_scenario(base, source)
    except SceneError as e:
        raise SceneError(source, f"scenario.{e.key_path}", e.problem) from None
    return base


def derived_seed(sweep_seed: int, parameters: str) -> int:
    """A seed in [0, 2^31) from the sweep seed and an episode's parameter string."""
    digest = hashlib.sha256(f"{int(sweep_seed)}\0{parameters}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


# Defaults that changed since episode keys were introduced, at their old values: the
# digest is taken against these, so a row run under an old default never counts as done
# under the new one (reflection_bounces went from 0 to 3; rows flown with reflections
# keep their keys, direct-light rows of the old default get new ones).
_KEY_BASELINE_OVERRIDES = {"reflection_bounces": 0}


def _config_digest(base: Scenario) -> str:
    """8 hex digits over the base scenario's non-axis fields that differ from the
    key baseline (the defaults, _KEY_BASELINE_OVERRIDES applied), and the reflection
    transport's version where reflections are on: a changed setting (duration,
    bounces, noise...) or transport makes new keys, so a rerun with it does not take
    the old rows as done."""
    defaults = dataclasses.asdict(dataclasses.replace(Scenario(), **_KEY_BASELINE_OVERRIDES))
    changed = {k: v for k, v in dataclasses.asdict(base).items()
               if k not in _AXIS_FIELDS and v != defaults.get(k)}
    if base.reflection_bounces > 0:
        # rows flown on an older light transport are not this one's results
        changed["reflection_transport"] = REFLECTION_TRANSPORT_VERSION
    text = json.dumps(changed, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def axis_label(spec, resolved) -> str:
    """A rig's or vehicle's label in keys and results: a shipped one's name; for one
    from a file or written inline, its own name and 8 hex digits of its numbers, so
    that an edited file makes new keys rather than resuming on rows the old one flew."""
    if isinstance(spec, str) and spec == resolved.name:
        return spec
    text = json.dumps(dataclasses.asdict(resolved), sort_keys=True)
    return f"{resolved.name}#{hashlib.sha256(text.encode()).hexdigest()[:8]}"


def _numbers(values) -> str:
    return ",".join(repr(float(v)) for v in values)


def expand(spec: SweepSpec | str | Path, source=None) -> list[EpisodeSpec]:
    """The episodes of the grid, in a fixed order (scene, light, rig, vehicle, start,
    yaw, replicate). Raises SceneError naming the key of any bad axis value."""
    if not isinstance(spec, SweepSpec):
        source = source or spec
        spec = load_sweep_spec(spec)
    source = source or "<sweep>"
    base = base_scenario(spec, source)
    _check_axes(spec, source)
    scene_files = [str(Path(f).resolve()) for f in (spec.scenes or [base.scene_file])]
    names = [Path(f).name for f in scene_files]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise SceneError(source, f"scenes[{i}]", f"a second scene named {name}; "
                             "scene file names label the results and must differ")
    digest = _config_digest(base)
    rig_axis = [(r, axis_label(r, rigs.resolve_rig(r, source)))
                for r in spec.rigs or [base.rig]]
    vehicle_axis = [(v, axis_label(v, vehicle.resolve_vehicle(v, source)))
                    for v in spec.vehicles or [base.vehicle]]
    episodes, keys = [], set()
    for scene_index, scene_file in enumerate(scene_files):
        where = f"scenes[{scene_index}]" if spec.scenes else "scenario.scene_file"
        try:
            scene = load_scene(scene_file)
        except SceneError as e:
            raise SceneError(source, where, str(e)) from None
        starts = _starts(spec, base, scene, scene_file, source)
        for light in spec.light_sources or [""]:
            for rig, rig_name in rig_axis:
                for vehicle_spec, vehicle_name in vehicle_axis:
                    for start_key, start_name, p, named_yaw in starts:
                        for yaw in spec.start_yaws_deg or [named_yaw]:
                            grid_point = (
                                f"scene={names[scene_index]}|light={light or '-'}|"
                                f"rig={rig_name}|vehicle={vehicle_name}|"
                                f"start={start_name or _numbers(p)}|yaw={float(yaw)!r}")
                            for replicate, (parameters, seed) in enumerate(
                                    _replicates(spec, grid_point)):
                                scenario = dataclasses.replace(
                                    base, scene_file=str(scene_file), rig=rig,
                                    vehicle=vehicle_spec, start=[float(v) for v in p],
                                    start_yaw_deg=float(yaw), start_name="", seed=seed)
                                _check_start(scenario, scene, source, start_key)
                                key = f"{parameters}|cfg={digest}"
                                if key in keys:
                                    raise SceneError(source, start_key, "the grid holds "
                                                     f"this episode twice: {key}")
                                keys.add(key)
                                episodes.append(EpisodeSpec(
                                    key=key, scenario=scenario, scene=names[scene_index],
                                    light_source=light, start_name=start_name,
                                    replicate=replicate, rig=rig_name,
                                    vehicle=vehicle_name))
    return episodes


def _replicates(spec: SweepSpec, grid_point: str) -> list[tuple[str, int]]:
    """[(parameter string, seed)] of the replicates at one grid point."""
    if spec.episode_seeds:
        return [(f"{grid_point}|seed={int(seed)}", int(seed)) for seed in spec.episode_seeds]
    return [(f"{grid_point}|rep={replicate}",
             derived_seed(spec.sweep_seed, f"{grid_point}|rep={replicate}"))
            for replicate in range(spec.seeds)]


def _check_axes(spec: SweepSpec, source) -> None:
    for i, rig in enumerate(spec.rigs):
        rigs.resolve_rig(rig, source, f"rigs[{i}]")
    for i, name in enumerate(spec.vehicles):
        vehicle.resolve_vehicle(name, source, f"vehicles[{i}]")
    for i, name in enumerate(spec.light_sources):
        if name not in PAPER_SOURCE_NAMES:
            raise SceneError(source, f"light_sources[{i}]", f"unknown light source "
                             f"'{name}'; expected one of {', '.join(PAPER_SOURCE_NAMES)}")
    for i, p in enumerate(spec.starts):
        if len(p) != 3 or not all(math.isfinite(v) for v in p):
            raise SceneError(source, f"starts[{i}]", f"expected [x, y, z] in m, got {p}")
    for i, yaw in enumerate(spec.start_yaws_deg):
        if not math.isfinite(yaw):
            raise SceneError(source, f"start_yaws_deg[{i}]", f"expected a finite angle, "
                             f"got {yaw}")
    if spec.seeds < 1:
        raise SceneError(source, "seeds", f"need at least 1 replicate, got {spec.seeds}")
    if spec.episode_seeds and spec.seeds != 1:
        raise SceneError(source, "episode_seeds", "give seeds or episode_seeds, not both")
    for i, seed in enumerate(spec.episode_seeds):
        if problem := seed_problem(seed):
            raise SceneError(source, f"episode_seeds[{i}]", problem)


def _starts(spec, base, scene, scene_file, source) -> list:
    """[(spec key, start name, p_W [m], yaw [deg])] of the start axis in one scene."""
    starts = [(f"starts[{i}]", "", list(p), base.start_yaw_deg)
              for i, p in enumerate(spec.starts)]
    for i, name in enumerate(spec.start_names):
        if name not in scene.starts:
            raise SceneError(source, f"start_names[{i}]", f"scene {scene_file} has no start "
                             f"'{name}'; it has: {', '.join(scene.starts) or 'none'}")
        p_W, yaw = start_pose(scene, name, scene_file)
        starts.append((f"start_names[{i}]", name, p_W.tolist(), math.degrees(yaw)))
    if spec.all_named_starts:
        for name in scene.starts:
            if name not in spec.start_names:
                p_W, yaw = start_pose(scene, name, scene_file)
                starts.append((f"starts.{name} of {Path(scene_file).name}", name,
                               p_W.tolist(), math.degrees(yaw)))
    if not starts:
        if base.start_name:
            p_W, yaw = start_pose(scene, base.start_name, scene_file)
            starts.append(("scenario.start_name", base.start_name, p_W.tolist(),
                           math.degrees(yaw)))
        else:
            starts.append(("scenario.start", "", list(base.start), base.start_yaw_deg))
    return starts


def _check_start(scenario: Scenario, scene, source, start_key) -> None:
    try:
        resolved_start(scenario, scene)
    except SceneError as e:
        raise SceneError(source, start_key, f"in {Path(scenario.scene_file).name}: "
                         f"{e.problem}") from None
