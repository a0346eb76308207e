"""Sweeps: a grid of landing episodes run in parallel, each appended to a results file.

A :class:`SweepSpec` (typed YAML, example in ``scenes/sweeps/``) names a base scenario
and the axes of the grid: scenes, light sources, rigs, vehicles, starts, start yaws and
the number of seeds per grid point. :func:`expand` turns it into one
:class:`EpisodeSpec` per grid point and replicate, each with a stable ``key`` and a seed
derived from the sweep seed and the episode's parameters alone, so an episode's result
does not depend on the order, the worker count or which other episodes are in the grid.

:func:`run_sweep` runs the episodes whose keys are not yet in the results file
(aira_drake.evaluation.results: one CSV row per finished episode, fsync'ed at once), in a
pool of spawned worker processes or on a Dask cluster. An interrupted sweep keeps every
finished row; running it again runs only what is missing.

Drake is imported lazily, in :func:`run_episode_task`, which each worker calls.
"""

import dataclasses
import hashlib
import json
import math
import multiprocessing
import signal
import sys
import threading
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from aira_drake.guidance import rigs
from aira_drake.vehicle import airframe as vehicle
from aira_drake.scenario import Scenario, load_scenario, resolved_start, validate_scenario
from aira_drake.scene.loading import load_scene
from aira_drake.scene.placement import start_pose
from aira_drake.scene.schema import PAPER_SOURCE_NAMES, PaperSource
from aira_drake.typed_yaml import SceneError, load_typed_yaml
from aira_drake.evaluation.results import (COLUMNS, PARAMETER_COLUMNS, ResultsFile,  # noqa: F401
                                      load_results, result_columns)

# The Scenario fields the axes set; the rest of the base scenario applies to every episode.
_AXIS_FIELDS = ("scene_file", "vehicle", "rig", "start", "start_yaw_deg", "start_name", "seed")


@dataclasses.dataclass
class SweepSpec:
    """A grid of episodes. An empty axis takes the base scenario's value; paths in a
    file are relative to it."""

    scenario_file: str = ""  # base scenario file; "" = the inline `scenario` or defaults
    scenario: Scenario | None = None  # inline base scenario (not with scenario_file)
    scenes: list[str] = dataclasses.field(default_factory=list)  # scene files
    # aira_drake.scene.schema.PAPER_SOURCE_NAMES: the pattern put into every emitter of the
    # scene (its position and radiant power stay); empty = the scene's own emitters.
    light_sources: list[str] = dataclasses.field(default_factory=list)
    rigs: list[str] = dataclasses.field(default_factory=list)  # aira_drake.guidance.rigs names
    vehicles: list[str] = dataclasses.field(default_factory=list)  # palm | mini2
    starts: list[list[float]] = dataclasses.field(default_factory=list)  # [x, y, z], m
    # Named starts of the scenes (each scene must have every name); with `starts`, the
    # start axis is both lists together.
    start_names: list[str] = dataclasses.field(default_factory=list)
    all_named_starts: bool = False  # true: every named start of each scene joins the axis
    # deg; empty: the base yaw for coordinate starts, the scene's yaw for named ones.
    start_yaws_deg: list[float] = dataclasses.field(default_factory=list)
    seeds: int = 1  # replicates per grid point (raise it later: only the new ones run)
    sweep_seed: int = 0  # with the parameters, determines every episode's seed


@dataclasses.dataclass
class EpisodeSpec:
    """One episode of a sweep: its key, its labels and its full scenario."""

    key: str  # unique in the sweep and stable across runs of the same spec
    scenario: Scenario  # explicit start (start_name ""), derived seed
    scene: str  # scene file name
    light_source: str  # "" = the scene's own emitters
    start_name: str  # "" for a start given as coordinates
    replicate: int

    def parameter_columns(self) -> dict:
        s = self.scenario
        return {
            "key": self.key, "scene": self.scene, "light_source": self.light_source,
            "rig": s.rig, "vehicle": s.vehicle, "start_name": self.start_name,
            "start_x_m": s.start[0], "start_y_m": s.start[1], "start_z_m": s.start[2],
            "start_yaw_deg": s.start_yaw_deg, "replicate": self.replicate, "seed": s.seed,
            "duration_s": s.duration_s, "reflection_bounces": s.reflection_bounces,
        }


@dataclasses.dataclass
class SweepSummary:
    """What one run_sweep call did."""

    total: int  # episodes in the grid
    already_done: int  # found in the results file and skipped
    ran: int  # finished and appended in this call
    failed: list  # [(key, error text)] of episodes that raised (not appended)
    outcomes: dict  # outcome -> count, over the episodes run in this call
    wall_time_s: float

    @property
    def episodes_per_minute(self) -> float:
        return 60.0 * self.ran / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def summary_line(self) -> str:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(self.outcomes.items())) or "none"
        return (f"ran {self.ran} of {self.total} episodes ({self.already_done} already done, "
                f"{len(self.failed)} failed) in {self.wall_time_s:.1f} s, "
                f"{self.episodes_per_minute:.1f} episodes/min; outcomes: {counts}")


class SweepInterrupted(KeyboardInterrupt):
    """SIGTERM during a sweep; finished rows are kept, a rerun resumes."""


# ----------------------------------------------------------------------------------
# Spec -> episodes.
# ----------------------------------------------------------------------------------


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


def _config_digest(base: Scenario) -> str:
    """8 hex digits over the base scenario's non-axis fields that differ from the
    defaults: a changed setting (duration, bounces, noise...) makes new keys, so a rerun
    with it does not take the old rows as done."""
    defaults = dataclasses.asdict(Scenario())
    changed = {k: v for k, v in dataclasses.asdict(base).items()
               if k not in _AXIS_FIELDS and v != defaults.get(k)}
    text = json.dumps(changed, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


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
    episodes, keys = [], {}
    for scene_index, scene_file in enumerate(scene_files):
        where = f"scenes[{scene_index}]" if spec.scenes else "scenario.scene_file"
        try:
            scene = load_scene(scene_file)
        except SceneError as e:
            raise SceneError(source, where, str(e)) from None
        starts = _starts(spec, base, scene, scene_file, source)
        for light in spec.light_sources or [""]:
            for rig in spec.rigs or [base.rig]:
                for vehicle_name in spec.vehicles or [base.vehicle]:
                    for start_key, start_name, p, named_yaw in starts:
                        yaws = spec.start_yaws_deg or [named_yaw]
                        for yaw in yaws:
                            for replicate in range(spec.seeds):
                                parameters = (
                                    f"scene={names[scene_index]}|light={light or '-'}|"
                                    f"rig={rig}|vehicle={vehicle_name}|"
                                    f"start={start_name or _numbers(p)}|"
                                    f"yaw={float(yaw)!r}|rep={replicate}")
                                scenario = dataclasses.replace(
                                    base, scene_file=str(scene_file), rig=rig,
                                    vehicle=vehicle_name, start=[float(v) for v in p],
                                    start_yaw_deg=float(yaw), start_name="",
                                    seed=derived_seed(spec.sweep_seed, parameters))
                                _check_start(scenario, scene, source, start_key)
                                key = f"{parameters}|cfg={digest}"
                                if key in keys:
                                    raise SceneError(source, start_key, "the grid holds "
                                                     f"this episode twice: {key}")
                                keys[key] = True
                                episodes.append(EpisodeSpec(
                                    key=key, scenario=scenario, scene=names[scene_index],
                                    light_source=light, start_name=start_name,
                                    replicate=replicate))
    return episodes


def _check_axes(spec: SweepSpec, source) -> None:
    for i, rig in enumerate(spec.rigs):
        try:
            rigs.make_rig(rig)
        except ValueError as e:
            raise SceneError(source, f"rigs[{i}]", str(e)) from None
    for i, name in enumerate(spec.vehicles):
        try:
            vehicle.vehicle_params(name)
        except ValueError as e:
            raise SceneError(source, f"vehicles[{i}]", str(e)) from None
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


# ----------------------------------------------------------------------------------
# One episode, in a worker.
# ----------------------------------------------------------------------------------

# Per thread (a Dask worker may run several threads): scene, geometry and reflections
# by (scene file, light source, bounces), built once per worker and reused.
_PREPARED = threading.local()


def scene_with_light_source(scene, light_source: str):
    """The scene with every emitter's pattern replaced by the named paper source."""
    if not light_source:
        return scene
    return dataclasses.replace(scene, emitters=[
        dataclasses.replace(e, pattern=PaperSource(name=light_source))
        for e in scene.emitters])


def _prepared(scenario: Scenario, light_source: str):
    cache = getattr(_PREPARED, "cache", None)
    if cache is None:
        cache = _PREPARED.cache = {}
    key = (scenario.scene_file, light_source, scenario.reflection_bounces)
    if key not in cache:
        from aira_drake.light import emitters
        from aira_drake.scene.geometry import SceneGeometry
        from aira_drake.light.reflections.model import ReflectionModel, default_cache_dir
        from aira_drake.light.reflections.settings import ReflectionSettings
        from aira_drake.scene.loading import scene_content_hash

        scene = scene_with_light_source(load_scene(scenario.scene_file), light_source)
        geometry = SceneGeometry.from_scene(scene)
        reflections = None
        if scenario.reflection_bounces > 0:
            # As MakeLandingDiagram builds them; the emitters enter the cache key.
            reflections = ReflectionModel.build(
                geometry, emitters.emitters_from_scene(scene),
                ReflectionSettings(bounces=scenario.reflection_bounces),
                cache_dir=default_cache_dir(),
                scene_hash=scene_content_hash(scenario.scene_file))
        cache[key] = (scene, geometry, reflections)
    return cache[key]


def run_episode_task(episode: EpisodeSpec) -> dict:
    """Runs one episode; {"key", "row"} on success, {"key", "error"} if it raised.

    The function every worker (process pool or Dask) runs; an exception is returned as
    text, not raised, so one bad episode does not stop the others.
    """
    try:
        from systems.run.episode_runner import run_episode

        scene, geometry, reflections = _prepared(episode.scenario, episode.light_source)
        result = run_episode(episode.scenario, scene=scene, geometry=geometry,
                             reflections=reflections)
        row = episode.parameter_columns()
        row.update(result_columns(dataclasses.asdict(result)))
        return {"key": episode.key, "row": row}
    except Exception:  # noqa: BLE001  (reported per episode in the summary)
        return {"key": episode.key, "error": traceback.format_exc()}


# ----------------------------------------------------------------------------------
# Running.
# ----------------------------------------------------------------------------------


def run_sweep(spec: SweepSpec | str | Path, results_path: str | Path, *, workers: int = 2,
              dask_scheduler=None, progress: bool = True) -> SweepSummary:
    """Runs the episodes of `spec` not yet in `results_path`, appending each as it ends.

    workers: processes of the local pool (spawned; 0 runs in this process).
    dask_scheduler: a Dask scheduler address ("tcp://host:8786"), or a
    distributed.Client / cluster; the episodes then run there and `workers` is unused.
    The Dask workers need this package importable and the scene files at the same paths.
    """
    start = time.perf_counter()
    episodes = expand(spec)
    with ResultsFile(results_path) as results, _terminate_as_interrupt():
        pending = [e for e in episodes if e.key not in results.keys]
        summary = SweepSummary(total=len(episodes), already_done=len(episodes) - len(pending),
                               ran=0, failed=[], outcomes={}, wall_time_s=0.0)
        bar = _progress_bar(len(pending), progress)
        if dask_scheduler is not None:
            outputs = _run_on_dask(pending, dask_scheduler)
        else:
            outputs = _run_on_pool(pending, workers)
        try:
            for out in outputs:
                if "row" in out:
                    results.append(out["row"])
                    summary.ran += 1
                    outcome = out["row"]["outcome"]
                    summary.outcomes[outcome] = summary.outcomes.get(outcome, 0) + 1
                else:
                    summary.failed.append((out["key"], out["error"]))
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(", ".join(
                        f"{k} {v}" for k, v in sorted(summary.outcomes.items()))
                        + (f", failed {len(summary.failed)}" if summary.failed else ""))
        finally:
            outputs.close()  # on an interrupt: ends the pool / cancels the Dask futures
            if bar is not None:
                bar.close()
    summary.wall_time_s = time.perf_counter() - start
    return summary


def _run_on_pool(episodes: list, workers: int):
    if not episodes:
        return
    if workers <= 0:
        for episode in episodes:
            yield run_episode_task(episode)
        return
    # Spawned, not forked: a fork of a process holding Drake and Embree state is fragile.
    executor = ProcessPoolExecutor(min(workers, len(episodes)),
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_ignore_sigint)
    futures = [executor.submit(run_episode_task, e) for e in episodes]
    try:
        for future in as_completed(futures):
            yield future.result()  # a dead worker raises BrokenProcessPool here
    except BaseException:
        # An interrupt: the running episodes are abandoned (not appended) and the workers
        # ended now, not after their episodes. (shutdown forgets the processes: first.)
        _terminate_workers(executor)
        executor.shutdown(wait=True, cancel_futures=True)
        raise
    executor.shutdown(wait=True)


def _terminate_workers(executor: ProcessPoolExecutor) -> None:
    terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(executor, "_processes", None) or {}).values()):
        process.terminate()
    for process in list((getattr(executor, "_processes", None) or {}).values()):
        process.join(timeout=10)


def _ignore_sigint():
    # Ctrl-C reaches the whole process group; the parent handles it and ends the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_on_dask(episodes: list, scheduler):
    if not episodes:
        return
    from distributed import Client, as_completed

    own_client = not isinstance(scheduler, Client)
    client = Client(scheduler) if own_client else scheduler
    futures = client.map(run_episode_task, episodes, pure=False)
    try:
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.cancel(futures)
        if own_client:
            client.close()


class _terminate_as_interrupt:
    """Within the block, SIGTERM raises SweepInterrupted (main thread only), so the
    pool is ended and the results file closed as on Ctrl-C."""

    def __enter__(self):
        self._previous = None
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGTERM, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        raise SweepInterrupted("SIGTERM")

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGTERM, self._previous)


def _progress_bar(total: int, enabled: bool):
    if not enabled or total == 0 or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="episode", file=sys.stderr, dynamic_ncols=True)


__all__ = ["SweepSpec", "EpisodeSpec", "SweepSummary", "SweepInterrupted", "expand",
           "load_sweep_spec", "run_sweep", "run_episode_task", "derived_seed",
           "scene_with_light_source", "load_results", "COLUMNS", "PARAMETER_COLUMNS"]
