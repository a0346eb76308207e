"""The episode experiments of the paper grids: expansion into scenarios, and a thin
runner that appends one CSV row per episode.

INTEGRATION NOTE: ``run_episodes`` / ``load_rows`` are a minimal local stand-in for
``systems.run.sweep.run_sweep`` / ``load_results`` (being written on the sweep
branch). Each experiment is one list of scenarios over the same axes a SweepSpec has
(scenes x rigs x starts x yaws x seeds on a base scenario) and writes its own CSV, with
the sweep's row columns plus ``final_x/y/z`` (where the drone came to rest, for the
landing scatter). Swapping in run_sweep means building one SweepSpec per experiment
in ``experiment_specs`` and calling it in ``run_experiment``; everything downstream
reads rows only.
"""

import csv
import dataclasses
import functools
import hashlib
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from aira_drake.guidance import rigs
from aira_drake.evaluation.paper.grids import PaperGrid, repo_path
from aira_drake.scenario import Scenario

EXPERIMENTS = ("light_field", "num_pd", "directions", "los", "range", "nlos")
GOLDEN_ANGLE_RAD = math.pi * (3.0 - math.sqrt(5.0))  # even bearings without a pattern

ROW_COLUMNS = ("key", "experiment", "scene", "rig", "start_x", "start_y", "start_z",
               "start_yaw_deg", "start_name", "seed", "outcome", "landing_error_m",
               "landing_time_s", "sim_time_s", "wall_time_s", "final_x", "final_y",
               "final_z", "final_leg_s", "los_jumps")
_TEXT_COLUMNS = {"key", "experiment", "scene", "rig", "start_name", "outcome"}


@dataclasses.dataclass
class EpisodeSpec:
    experiment: str
    scenario: Scenario

    @property
    def key(self) -> str:
        """Hash of the experiment and the scenario, with the scene file standing in by
        its content (so a key does not depend on where the checkout lives)."""
        fields = dataclasses.asdict(self.scenario)
        fields["scene_file"] = _file_digest(self.scenario.scene_file)
        text = json.dumps([self.experiment, fields], sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:16]


@functools.lru_cache(maxsize=64)
def _file_digest(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def rig_available(name: str) -> bool:
    """Whether rigs.make_rig knows ``name`` (the camera rig may not exist yet)."""
    try:
        rigs.make_rig(name)
    except ValueError:
        return False
    return True


def quadrant_starts(grid) -> list[list[float]]:
    values = np.linspace(grid.max_m / grid.points_per_side, grid.max_m,
                         grid.points_per_side)
    return [[float(x), float(y), grid.height_m] for y in values for x in values]


def source_scene_file(base_scene: Path, source: str, out_dir: Path) -> Path:
    """A copy of the LOS scene whose bulb radiates as paper source ``source``.

    Written as a scene file (not patched in memory) so that any runner taking scene
    files, the sweep included, flies it, and the reflection cache keys on its content.
    The base scene must name its source once, as ``!PaperSource {name: ...}``.
    """
    text = base_scene.read_text()
    marker = "!PaperSource {name: ir_bulb}"
    if text.count(marker) != 1:
        raise ValueError(f"{base_scene}: expected exactly one '{marker}' to replace")
    if source == "ir_bulb":
        return base_scene
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{base_scene.stem}__{source}.yaml"
    new_text = text.replace(marker, f"!PaperSource {{name: {source}}}")
    if not path.is_file() or path.read_text() != new_text:
        path.write_text(new_text)
    return path


def scene_source(scene_name: str) -> str:
    """The paper source of a scene file written by source_scene_file (else ir_bulb)."""
    stem = Path(scene_name).stem
    return stem.split("__", 1)[1] if "__" in stem else "ir_bulb"


def bearing_starts(distances_m, heights_m, per_point: int, offset: int = 0):
    """[x, y, z] at each distance and height, bearings stepped by the golden angle."""
    starts, k = [], offset
    for h in heights_m:
        for d in distances_m:
            for _ in range(per_point):
                b = k * GOLDEN_ANGLE_RAD
                starts.append([d * math.cos(b), d * math.sin(b), float(h)])
                k += 1
    return starts


def experiment_specs(grid: PaperGrid, experiment: str, out_dir: Path) -> list[EpisodeSpec]:
    """The episodes of one experiment; rigs that rigs.make_rig lacks are left out."""
    hall = str(repo_path(grid.scene))
    specs = []

    def add(scene, rig, starts, seeds, **fields):
        if not rig_available(rig):
            return
        for start in starts:
            for seed in seeds:
                specs.append(EpisodeSpec(experiment, Scenario(
                    scene_file=str(scene), rig=rig, start=list(start), seed=int(seed),
                    **fields)))

    if experiment == "light_field":
        e = grid.light_field
        for source in e.sources:
            scene = source_scene_file(Path(hall), source, out_dir / "scenes")
            add(scene, e.rig, quadrant_starts(e.grid), e.seeds, duration_s=e.duration_s)
    elif experiment == "num_pd":
        e = grid.num_pd
        for rig in e.rigs:
            add(hall, rig, quadrant_starts(e.grid), e.seeds, duration_s=e.duration_s)
    elif experiment == "directions":
        d = grid.directions
        s = np.linspace(-d.extent_m, d.extent_m, d.points_per_side)
        starts = [[float(x), float(y), d.height_m] for y in s for x in s
                  if math.hypot(x, y) > 0.05]
        for rig in d.camera_rigs:
            add(hall, rig, starts, [d.seed], duration_s=d.camera_probe_s)
    elif experiment == "los":
        e = grid.los
        starts = bearing_starts(e.distances_m, e.heights_m, e.bearings_per_point)
        for rig in e.rigs:
            add(hall, rig, starts, e.seeds, duration_s=e.duration_s)
    elif experiment == "range":
        e = grid.range
        starts = bearing_starts(e.distances_m, [e.height_m], e.trials, offset=1)
        for rig in e.rigs:
            add(hall, rig, starts, [0], duration_s=e.duration_s)
    elif experiment == "nlos":
        e = grid.nlos
        for env in e.envs:
            for name in env.starts:
                for seed in env.seeds:
                    specs.append(EpisodeSpec(experiment, Scenario(
                        scene_file=str(repo_path(env.scene)), rig=e.rig, start_name=name,
                        seed=int(seed), reflection_bounces=e.reflection_bounces,
                        duration_s=e.duration_s)))
    else:
        raise ValueError(f"unknown experiment '{experiment}'; known: {EXPERIMENTS}")
    return specs


def unavailable_rigs(grid: PaperGrid) -> list[str]:
    names = set(grid.los.rigs) | set(grid.range.rigs) | set(grid.directions.camera_rigs)
    names |= set(grid.num_pd.rigs) | {grid.light_field.rig, grid.nlos.rig}
    return sorted(n for n in names if not rig_available(n))


def episode_row(spec: EpisodeSpec, result) -> dict:
    """One CSV row from an EpisodeResult (the sweep's columns plus final_x/y/z)."""
    s = spec.scenario
    start = result.start_position_m
    arpd_t = next((t for t, phase in result.phases if phase == "arpd"), None)
    final_leg = (None if result.landing_time_s is None or arpd_t is None
                 else result.landing_time_s - arpd_t)
    return {"key": spec.key, "experiment": spec.experiment, "scene": result.scene,
            "rig": s.rig, "start_x": start[0], "start_y": start[1], "start_z": start[2],
            "start_yaw_deg": s.start_yaw_deg, "start_name": s.start_name, "seed": s.seed,
            "outcome": result.outcome, "landing_error_m": result.landing_error_m,
            "landing_time_s": result.landing_time_s, "sim_time_s": result.sim_time_s,
            "wall_time_s": result.wall_time_s, "final_x": result.final_position_m[0],
            "final_y": result.final_position_m[1], "final_z": result.final_position_m[2],
            "final_leg_s": final_leg, "los_jumps": len(result.los_jumps_s)}


def _run_one(spec: EpisodeSpec) -> dict:
    from systems.run.episode_runner import run_episode

    return episode_row(spec, run_episode(spec.scenario))


def load_rows(path: str | Path) -> list[dict]:
    """Rows of an experiment CSV, numbers parsed, empty cells as None."""
    path = Path(path)
    if not path.is_file():
        return []
    rows = []
    with path.open(newline="") as f:
        for raw in csv.DictReader(f):
            row = {}
            for name, value in raw.items():
                if name in _TEXT_COLUMNS:
                    row[name] = value
                elif value == "" or value is None:
                    row[name] = None
                else:
                    row[name] = float(value)
            rows.append(row)
    return rows


def _record_one(item):
    return record_trajectory(*item)


def _die_with_parent():
    """Worker initializer: on Linux, end this worker when the runner dies (an
    interrupted run would otherwise leave workers finishing their episodes)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6").prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _pool(workers: int):
    import multiprocessing

    context = multiprocessing.get_context("spawn")  # Drake is not fork-safe
    return ProcessPoolExecutor(max_workers=workers, mp_context=context,
                               initializer=_die_with_parent)


def record_trajectories(items, workers: int = 2) -> None:
    """record_trajectory for each (scenario, path), in ``workers`` processes."""
    if workers <= 1 or len(items) <= 1:
        for item in items:
            _record_one(item)
        return
    with _pool(workers) as pool:
        list(pool.map(_record_one, items, chunksize=1))


def run_episodes(specs: list[EpisodeSpec], results_path: str | Path, *, workers: int = 2,
                 progress=None) -> int:
    """Runs the specs whose key is not in results_path yet, appending a row each as it
    finishes (so an interrupted run resumes). Returns the number run."""
    path = Path(results_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    done = {row["key"] for row in load_rows(path)}
    todo = [s for s in specs if s.key not in done]
    if not todo:
        return 0
    new_file = not path.is_file() or path.stat().st_size == 0
    with path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=ROW_COLUMNS)
        if new_file:
            writer.writeheader()

        def write(row, i):
            writer.writerow({k: "" if row[k] is None else row[k] for k in ROW_COLUMNS})
            f.flush()
            if progress is not None:
                progress(i + 1, len(todo), row)

        if workers <= 1 or len(todo) == 1:
            for i, spec in enumerate(todo):
                write(_run_one(spec), i)
        else:
            with _pool(workers) as pool:
                for i, row in enumerate(pool.map(_run_one, todo, chunksize=1)):
                    write(row, i)
    return len(todo)


def experiment_csv(out_dir: Path, experiment: str) -> Path:
    return Path(out_dir) / "episodes" / f"{experiment}.csv"


def scenario_for_row(specs: list[EpisodeSpec], row: dict) -> Scenario:
    for spec in specs:
        if spec.key == row["key"]:
            return spec.scenario
    raise KeyError(f"no episode with key {row['key']} in this grid")


def record_trajectory(scenario: Scenario, path: Path) -> Path:
    """Re-flies one episode (a pure function of its scenario) and saves its path:
    t (s), p_WB (3, T) m, tilt (rad) and the phase index, as .npz."""
    from systems import diagram as names
    from systems.run.episode_runner import simulate_episode

    result, logs = simulate_episode(scenario)
    t, x = logs[names.LOG_STATE]
    t_tilt, tilt = logs[names.LOG_TILT]
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, t=t, p=x[4:7], t_tilt=t_tilt, tilt=np.ravel(tilt[0]),
                        outcome=result.outcome, rig=scenario.rig,
                        scene=os.path.basename(scenario.scene_file))
    return path


def write_rows(path: str | Path, rows) -> None:
    """Writes rows (dicts with ROW_COLUMNS) as a fresh experiment CSV."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=ROW_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if row.get(k) is None else row[k] for k in ROW_COLUMNS})
