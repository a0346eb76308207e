"""Runs a paper grid: light-only results, episode experiments, example trajectories,
then the figures and the report (``scripts/paper.py``, ``make paper``).

Each episode experiment is a sweep (aira_drake.evaluation.paper.experiments) run by the
batch runner (systems.run.batch) into its own results file, so an interrupted run
resumes where it stopped. The files land in one results directory
(aira_drake.evaluation.paper.results_dir); the figures and the report are drawn from
those files alone (aira_drake.evaluation.paper.figures, .report).
"""

import json
import os
import time
from pathlib import Path

import numpy as np

from aira_drake.evaluation.paper import results_dir as files
from aira_drake.guidance import rigs
from aira_drake.evaluation.paper.experiments import (EXPERIMENTS, example_episodes,
                                                     experiment_episodes, unavailable_rigs)
from aira_drake.evaluation.paper.figures import make_figures
from aira_drake.evaluation.paper.grids import REPO_ROOT, PaperGrid, load_grid
from aira_drake.evaluation.paper.light import light_results
from aira_drake.evaluation.paper.report import write_report
from systems.run.batch import SweepSummary, map_all, prepared_scene, run_episodes

STAGES = ("light", *EXPERIMENTS, "trajectories", "figures", "report")
# Experiments whose example paths the figures draw (los: the power budget's servo log).
TRAJECTORY_EXPERIMENTS = ("light_field", "num_pd", "nlos", "los")


class PaperRunError(RuntimeError):
    """Episodes of an experiment raised; the others are kept, a rerun retries them."""


def parse_stages(text: str | None) -> tuple[str, ...]:
    """The stages of a comma-separated list (None or "": all); ValueError naming any
    unknown one."""
    if not text:
        return STAGES
    stages = tuple(s.strip() for s in text.split(","))
    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        raise ValueError(f"unknown stage(s) {unknown}; known: {', '.join(STAGES)}")
    return stages


def run_experiment(grid: PaperGrid, out_dir, experiment: str, *, workers: int,
                   dask_scheduler=None, progress: bool = False) -> SweepSummary:
    """Runs the experiment's episodes not yet in its results file."""
    return run_episodes(experiment_episodes(grid, experiment),
                        files.experiment_csv(out_dir, experiment), workers=workers,
                        dask_scheduler=dask_scheduler, progress=progress)


def record_trajectory(job) -> Path:
    """Re-flies one episode (a pure function of its scenario) and saves its path:
    t (s), p (3, T) m of p_WB, tilt (rad) and its times, as .npz.

    job: (EpisodeSpec, path). The file appears complete or not at all.
    """
    from systems import diagram as names
    from systems.run.episode_runner import simulate_episode

    episode, path = job
    scenario = episode.scenario
    scene, geometry, reflections = prepared_scene(scenario, episode.light_source)
    result, logs = simulate_episode(scenario, scene=scene, geometry=geometry,
                                    reflections=reflections)
    t, x = logs[names.LOG_STATE]
    t_tilt, tilt = logs[names.LOG_TILT]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    with open(partial, "wb") as f:
        # x[4:7]: the rows of p_WB in the free-body state (frames.split_drone_state).
        np.savez_compressed(f, t=t, p=x[4:7], t_tilt=t_tilt, tilt=np.ravel(tilt[0]),
                            outcome=result.outcome, rig=rigs.rig_label(scenario.rig),
                            scene=os.path.basename(scenario.scene_file))
    os.replace(partial, path)
    return path


def missing_trajectories(grid: PaperGrid, out_dir) -> list[tuple]:
    """[(EpisodeSpec, path)] of the example trajectories not yet on disk."""
    jobs = []
    for experiment in TRAJECTORY_EXPERIMENTS:
        episodes = experiment_episodes(grid, experiment)
        for group, chosen in example_episodes(grid, experiment, episodes).items():
            for episode in chosen:
                path = files.trajectory_path(out_dir, experiment, group, episode.key)
                if not path.is_file():
                    jobs.append((episode, path))
    return jobs


def run_paper(grid: PaperGrid, out_dir, *, stages=STAGES, workers=None, dask_scheduler=None,
              progress: bool = False, log=print, command: str = "", grid_file: str = "",
              command_prefix: str = "") -> dict:
    """Runs the named stages in order; returns the manifest (also written to disk).

    workers: episode processes (default: the grid's); dask_scheduler: run the episodes
    and trajectories on that Dask scheduler instead (systems.run.batch). Raises
    PaperRunError after an experiment some of whose episodes raised.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manifest_path = out / files.MANIFEST_FILE
    manifest = files.read_manifest(out)
    manifest.update({"grid": grid.name, "command": command or manifest.get("command", ""),
                     "grid_file": grid_file or manifest.get("grid_file", ""),
                     "command_prefix": command_prefix or manifest.get("command_prefix", ""),
                     "unavailable_rigs": unavailable_rigs(grid)})
    manifest.setdefault("stage_wall_s", {})
    workers = workers or grid.workers
    for stage in STAGES:
        if stage not in stages:
            continue
        start = time.perf_counter()
        if stage == "light":
            (out / files.LIGHT_FILE).write_text(json.dumps(light_results(grid)))
        elif stage in EXPERIMENTS:
            summary = run_experiment(grid, out, stage, workers=workers,
                                     dask_scheduler=dask_scheduler, progress=progress)
            log(f"{stage}: {summary.total} episodes ({summary.ran} run now)")
            if summary.failed:
                key, error = summary.failed[0]
                raise PaperRunError(f"{stage}: {len(summary.failed)} episodes failed "
                                    f"(rerun to retry them); the first, {key}:\n{error}")
        elif stage == "trajectories":
            jobs = missing_trajectories(grid, out)
            map_all(record_trajectory, jobs, workers=workers, dask_scheduler=dask_scheduler)
            log(f"trajectories: {len(jobs)} re-flown")
        elif stage == "figures":
            make_figures(grid, out)
        elif stage == "report":
            manifest_path.write_text(json.dumps(manifest, indent=2))
            write_report(grid, out)
        manifest["stage_wall_s"][stage] = round(time.perf_counter() - start, 1)
        log(f"stage {stage}: {manifest['stage_wall_s'][stage]} s")
        manifest_path.write_text(json.dumps(manifest, indent=2))
    return manifest


def repo_relative(path) -> str:
    """The path relative to the repository root where it lies inside it, else absolute
    (how the manifest and the report name a grid file)."""
    resolved = Path(path).resolve()
    try:
        return str(resolved.relative_to(REPO_ROOT))
    except ValueError:
        return str(resolved)


def run_paper_command(grid_file, out_dir, *, grid_flag: str = "", arguments=(),
                      stages=STAGES, workers=None, dask_scheduler=None,
                      progress: bool = False, log=print) -> dict:
    """What scripts/paper.py does with its parsed arguments: loads the grid (SceneError
    on a bad one), runs the stages and records the commands that reproduce each.

    grid_flag: "--quick" or "--full" when the grid was chosen so ("" = --grid FILE);
    arguments: the script's command-line arguments, quoted in the report.
    """
    grid = load_grid(grid_file)
    grid_name = repo_relative(grid_file)
    prefix = f"python scripts/paper.py {grid_flag or f'--grid {grid_name}'} --out {out_dir}"
    return run_paper(grid, out_dir, stages=stages, workers=workers,
                     dask_scheduler=dask_scheduler, progress=progress, log=log,
                     command=" ".join(["python scripts/paper.py", *arguments]),
                     grid_file=grid_name, command_prefix=prefix)
