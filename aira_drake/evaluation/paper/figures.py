"""The eight paper figures of a results directory, drawn from its files alone
(``scripts/figures.py``, and the ``figures`` stage of systems.run.paper)."""

from pathlib import Path

from aira_drake.evaluation.paper import metrics as pm
from aira_drake.evaluation.paper import plots as pp
from aira_drake.evaluation.paper.grids import PaperGrid, repo_path
from aira_drake.evaluation.paper.results_dir import (experiment_rows, load_light_results,
                                                     load_trajectories)
from aira_drake.scene.loading import load_scene

FIGURES = {1: "fig1_light_fields.png", 2: "fig2_num_pd.png", 3: "fig3_tilt.png",
           4: "fig4_yaw_sweep.png", 5: "fig5_directions.png", 6: "fig6_los.png",
           7: "fig7_range.png", 8: "fig8_nlos.png"}


def operating_ranges(grid: PaperGrid, out_dir) -> dict:
    """rig -> operating range (m) from the range experiment's rows."""
    return pm.operating_ranges(experiment_rows(grid, out_dir, "range"),
                               grid.range.reliable_fraction)


def make_figures(grid: PaperGrid, out_dir) -> list[Path]:
    """Writes the figures that have data; returns their paths."""
    out = Path(out_dir)
    light = load_light_results(out)
    ranges = operating_ranges(grid, out)
    written = []
    rows = experiment_rows(grid, out, "light_field")
    if rows:
        written.append(pp.plot_light_field_comparison(
            rows, load_trajectories(out, "light_field"), out / FIGURES[1]))
    rows = experiment_rows(grid, out, "num_pd")
    if rows:
        written.append(pp.plot_num_pd(rows, load_trajectories(out, "num_pd"), out / FIGURES[2]))
    if light is not None:
        written.append(pp.plot_tilt_sweep(light, out / FIGURES[3]))
        written.append(pp.plot_yaw_sweep(light, out / FIGURES[4]))
        written.append(pp.plot_directions(light, experiment_rows(grid, out, "directions"),
                                          out / FIGURES[5], ranges))
    rows = experiment_rows(grid, out, "los")
    if rows:
        written.append(pp.plot_los(rows, out / FIGURES[6], ranges))
    rows = experiment_rows(grid, out, "range")
    if rows:
        written.append(pp.plot_operating_range(rows, out / FIGURES[7],
                                               grid.range.reliable_fraction))
    rows = experiment_rows(grid, out, "nlos")
    if rows:
        scenes = {Path(env.scene).name: load_scene(repo_path(env.scene))
                  for env in grid.nlos.envs}
        written.append(pp.plot_nlos(rows, load_trajectories(out, "nlos"), scenes,
                                    out / FIGURES[8]))
    return written
