"""Runs a paper grid: light-only results, episode experiments, example trajectories,
then the figures and the report (``scripts/paper.py``, ``make paper``).

Everything lands under one results directory::

    light.json                 figures 3-5 (photodiode part), aira_drake.evaluation.paper.light
    episodes/<experiment>.csv  one row per episode (resumable: rows append)
    trajectories/<experiment>/<key>.npz   example paths, re-flown from their scenario
    manifest.json              grid, unavailable rigs, stage wall times
    fig1_light_fields.png ... fig8_nlos.png, report.md
"""

import json
import math
import time
from pathlib import Path

import numpy as np

from systems.run import paper_episodes as pe
from aira_drake.evaluation.paper import light as pl
from aira_drake.evaluation.paper import metrics as pm
from aira_drake.evaluation.paper.grids import PaperGrid, repo_path
from aira_drake.scene.loading import load_scene

FIGURES = {1: "fig1_light_fields.png", 2: "fig2_num_pd.png", 3: "fig3_tilt.png",
           4: "fig4_yaw_sweep.png", 5: "fig5_directions.png", 6: "fig6_los.png",
           7: "fig7_range.png", 8: "fig8_nlos.png"}
STAGES = ("light", *pe.EXPERIMENTS, "trajectories", "figures", "report")


def light_results(grid: PaperGrid) -> dict:
    """Figures 3, 4 and the photodiode half of 5, as JSON-ready lists."""
    field = pl.FreeField.from_scene(load_scene(repo_path(grid.scene)))
    t = grid.tilt
    tilts = np.radians(np.arange(0.0, 90.0 + 1e-9, t.tilt_step_deg))
    best_d = np.arange(t.best_tilt_step_m, t.best_tilt_max_m + 1e-9, t.best_tilt_step_m)
    best = pl.best_tilt_rad(field, best_d, t.height_m)
    side_beyond, down_within = pl.tilt_crossovers_m(best_d, best)
    y = grid.yaw
    yaws = np.linspace(0.0, 2.0 * math.pi, 181)
    rng = np.random.default_rng(y.seed)
    rms = {}
    for key, tilt in (("side", 0.0), ("down", 0.5 * math.pi)):
        errors = pl.yaw_direction_errors(field, y.range_distances_m, y.height_m, tilt,
                                         y.samples_per_turn, y.trials, rng)
        rms[key] = np.sqrt(np.mean(errors**2, axis=1))
    bands = {k: pl.accurate_band_m(y.range_distances_m, v, math.radians(y.accurate_deg))
             for k, v in rms.items()}
    d = grid.directions
    s = np.linspace(-d.extent_m, d.extent_m, d.points_per_side)
    pts = np.array([[a, b] for b in s for a in s if math.hypot(a, b) > 0.05])
    rng = np.random.default_rng(d.seed)
    rigs_out = {}
    for rig in d.rigs:
        dirs, err = pl.arpd_direction_field(field, rig, pts, d.height_m, d.trials,
                                            d.samples_averaged, rng)
        rigs_out[rig] = {"directions_first_trial": np.nan_to_num(dirs[0]).tolist(),
                         "errors_deg": np.degrees(err).tolist()}
    return {
        "tilt": {"height_m": t.height_m, "distances_m": list(t.distances_m),
                 "tilts_deg": np.degrees(tilts).tolist(),
                 "readings_v": pl.tilt_sweep(field, t.distances_m, t.height_m, tilts).tolist(),
                 "best_distances_m": best_d.tolist(), "best_tilt_deg": np.degrees(best).tolist(),
                 "side_beyond_m": side_beyond, "down_within_m": down_within},
        "yaw": {"height_m": y.height_m, "distances_m": list(y.distances_m),
                "yaws_deg": np.degrees(yaws).tolist(),
                "side_v": pl.yaw_sweep(field, y.distances_m, y.height_m, 0.0, yaws).tolist(),
                "down_v": pl.yaw_sweep(field, y.distances_m, y.height_m, 0.5 * math.pi,
                                       yaws).tolist(),
                "range_distances_m": list(y.range_distances_m),
                "side_rms_deg": np.degrees(rms["side"]).tolist(),
                "down_rms_deg": np.degrees(rms["down"]).tolist(),
                "accurate_deg": y.accurate_deg, "side_band_m": bands["side"],
                "down_band_m": bands["down"]},
        "directions": {"height_m": d.height_m, "points_xy": pts.tolist(), "rigs": rigs_out},
    }


def example_specs(grid: PaperGrid, experiment: str, specs) -> dict:
    """group -> the specs whose paths are drawn (deterministic, spread over the grid)."""
    def spread(items, k):
        if k <= 0 or not items:
            return []
        idx = np.unique(np.linspace(0, len(items) - 1, min(k, len(items))).round().astype(int))
        return [items[i] for i in idx]

    groups = {}
    if experiment == "light_field":
        for spec in specs:
            groups.setdefault(pe.scene_source(spec.scenario.scene_file), []).append(spec)
        return {g: spread(v, grid.light_field.examples) for g, v in groups.items()}
    if experiment == "num_pd":
        for spec in specs:
            groups.setdefault(spec.scenario.rig, []).append(spec)
        return {g: spread(v, grid.num_pd.examples) for g, v in groups.items()}
    if experiment == "nlos":
        for spec in specs:
            groups.setdefault(Path(spec.scenario.scene_file).name, []).append(spec)
        out = {}
        for g, v in groups.items():
            by_start = {}
            for spec in v:
                by_start.setdefault(spec.scenario.start_name, spec)
            firsts = list(by_start.values())
            out[g] = (firsts + [s for s in v if s not in firsts])[:grid.nlos.examples_per_env]
        return out
    if experiment == "los":  # one AIRA flight: the servo's duty for the power budget
        aira = [s for s in specs if s.scenario.rig == "aira"]
        return {"aira": aira[-1:]} if aira else {}
    return {}


def trajectory_path(out_dir: Path, experiment: str, group: str, key: str) -> Path:
    return Path(out_dir) / "trajectories" / experiment / f"{group}__{key}.npz"


def load_trajectories(out_dir: Path, experiment: str) -> dict:
    """group -> [{"p", "t", "tilt", "t_tilt", "outcome", "rig", "scene"}]."""
    groups = {}
    folder = Path(out_dir) / "trajectories" / experiment
    for path in sorted(folder.glob("*.npz")) if folder.is_dir() else []:
        with np.load(path) as data:
            item = {k: data[k] for k in data.files}
        for k in ("outcome", "rig", "scene"):
            item[k] = str(item[k])
        groups.setdefault(path.name.split("__", 1)[0], []).append(item)
    return groups


def run_paper(grid: PaperGrid, out_dir, *, stages=STAGES, workers=None, log=print,
              command: str = "", grid_file: str = "", command_prefix: str = "") -> dict:
    """Runs the named stages in order; returns the manifest (also written to disk)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manifest_path = out / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    manifest.update({"grid": grid.name, "command": command or manifest.get("command", ""),
                     "grid_file": grid_file or manifest.get("grid_file", ""),
                     "command_prefix": command_prefix or manifest.get("command_prefix", ""),
                     "unavailable_rigs": pe.unavailable_rigs(grid)})
    manifest.setdefault("stage_wall_s", {})
    workers = workers or grid.workers
    for stage in STAGES:
        if stage not in stages:
            continue
        start = time.perf_counter()
        if stage == "light":
            (out / "light.json").write_text(json.dumps(light_results(grid)))
        elif stage in pe.EXPERIMENTS:
            specs = pe.experiment_specs(grid, stage, out)
            n = pe.run_episodes(specs, pe.experiment_csv(out, stage), workers=workers)
            log(f"{stage}: {len(specs)} episodes ({n} run now)")
        elif stage == "trajectories":
            todo = []
            for experiment in ("light_field", "num_pd", "nlos", "los"):
                specs = pe.experiment_specs(grid, experiment, out)
                for group, chosen in example_specs(grid, experiment, specs).items():
                    for spec in chosen:
                        path = trajectory_path(out, experiment, group, spec.key)
                        if not path.is_file():
                            todo.append((spec.scenario, path))
            pe.record_trajectories(todo, workers=workers)
            log(f"trajectories: {len(todo)} re-flown")
        elif stage == "figures":
            from aira_drake.evaluation.paper.report import make_figures

            make_figures(grid, out)
        elif stage == "report":
            from aira_drake.evaluation.paper.report import write_report

            manifest_path.write_text(json.dumps(manifest, indent=2))
            write_report(grid, out)
        manifest["stage_wall_s"][stage] = round(time.perf_counter() - start, 1)
        log(f"stage {stage}: {manifest['stage_wall_s'][stage]} s")
        manifest_path.write_text(json.dumps(manifest, indent=2))
    return manifest


def operating_ranges(grid: PaperGrid, out_dir) -> dict:
    """rig -> operating range (m) from the range experiment's rows."""
    rows = pe.load_rows(pe.experiment_csv(out_dir, "range"))
    return {rig: pm.operating_range_m(r, grid.range.reliable_fraction)
            for rig, r in pm.group_by(rows, "rig").items()}


def grid_for_results(out_dir):
    """(PaperGrid, grid file) that produced a results directory (its manifest)."""
    from aira_drake.evaluation.paper.grids import load_grid

    manifest_path = Path(out_dir) / "manifest.json"
    if not manifest_path.is_file():
        raise FileNotFoundError(f"{manifest_path}: not a paper results directory "
                                "(run scripts/paper.py first)")
    grid_file = json.loads(manifest_path.read_text()).get("grid_file")
    if not grid_file:
        raise ValueError(f"{manifest_path}: names no grid_file")
    return load_grid(repo_path(grid_file)), grid_file
