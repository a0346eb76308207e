"""The paper grids' episode experiments as sweeps.

Each experiment of a :class:`~aira_drake.evaluation.paper.grids.PaperGrid` is one or
more SweepSpecs (aira_drake.evaluation.sweep_spec) on the grid's scenes: the paper's
start layouts (a quadrant grid, bearings at ground distances), its rigs and light
sources as axes, and the seeds the grid names (``episode_seeds``, used as given). Their
episodes go to one results file per experiment (paper.results_dir), run by
systems.run.batch like any sweep.

Rigs that aira_drake.guidance.rigs does not know are left out of every experiment, and
the report says so (:func:`unavailable_rigs`).
"""

import dataclasses
import math
from pathlib import Path

import numpy as np

from aira_drake.evaluation.paper.grids import BeyondCase, PaperGrid, repo_path
from aira_drake.evaluation.sweep_spec import EpisodeSpec, SweepSpec, expand
from aira_drake.guidance import rigs
from aira_drake.scenario import Dc, Scenario, load_scenario

EXPERIMENTS = ("light_field", "num_pd", "directions", "los", "range", "nlos", "beyond")
GOLDEN_ANGLE_RAD = math.pi * (3.0 - math.sqrt(5.0))  # even bearings without a pattern


def rig_available(name: str) -> bool:
    """Whether rigs.make_rig knows ``name``."""
    try:
        rigs.make_rig(name)
    except ValueError:
        return False
    return True


def unavailable_rigs(grid: PaperGrid) -> list[str]:
    names = set(grid.los.rigs) | set(grid.range.rigs) | set(grid.directions.camera_rigs)
    names |= set(grid.num_pd.rigs) | {grid.light_field.rig, grid.nlos.rig}
    return sorted(n for n in names if not rig_available(n))


def quadrant_starts(grid) -> list[list[float]]:
    """[x, y, z] (m) on a QuadrantGrid, row by row (y outer, x inner)."""
    values = np.linspace(grid.max_m / grid.points_per_side, grid.max_m,
                         grid.points_per_side)
    return [[float(x), float(y), grid.height_m] for y in values for x in values]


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


def experiment_sweeps(grid: PaperGrid, experiment: str) -> list[SweepSpec]:
    """The sweeps of one experiment (none where its rigs are all unavailable)."""
    hall = str(repo_path(grid.scene))

    def sweep(rig_names, starts, seeds, scene=hall, light_sources=(), start_names=(),
              reflection_bounces=grid.reflection_bounces, **fields):
        known = [r for r in rig_names if rig_available(r)]
        if not known or not (starts or start_names):
            return []
        base = Scenario(scene_file=str(scene), reflection_bounces=reflection_bounces,
                        **fields)
        return [SweepSpec(scenario=base, rigs=known,
                          starts=[list(p) for p in starts], start_names=list(start_names),
                          light_sources=list(light_sources),
                          episode_seeds=[int(s) for s in seeds])]

    if experiment == "light_field":
        e = grid.light_field
        return sweep([e.rig], quadrant_starts(e.grid), e.seeds, light_sources=e.sources,
                     duration_s=e.duration_s)
    if experiment == "num_pd":
        e = grid.num_pd
        return sweep(e.rigs, quadrant_starts(e.grid), e.seeds, duration_s=e.duration_s)
    if experiment == "directions":
        d = grid.directions
        s = np.linspace(-d.extent_m, d.extent_m, d.points_per_side)
        starts = [[float(x), float(y), d.height_m] for y in s for x in s
                  if math.hypot(x, y) > 0.05]  # not over the pad
        return sweep(d.camera_rigs, starts, [d.seed], duration_s=d.camera_probe_s)
    if experiment == "los":
        e = grid.los
        return sweep(e.rigs, bearing_starts(e.distances_m, e.heights_m,
                                            e.bearings_per_point),
                     e.seeds, duration_s=e.duration_s)
    if experiment == "range":
        e = grid.range
        return sweep(e.rigs, bearing_starts(e.distances_m, [e.height_m], e.trials, offset=1),
                     [0], duration_s=e.duration_s)
    if experiment == "nlos":
        e = grid.nlos
        return [spec for env in e.envs
                for spec in sweep([e.rig], [], env.seeds, scene=repo_path(env.scene),
                                  start_names=env.starts,
                                  reflection_bounces=e.reflection_bounces,
                                  duration_s=e.duration_s)]
    if experiment == "beyond":
        return [spec for _, _, spec in _beyond_sweeps(grid)]
    raise ValueError(f"unknown experiment '{experiment}'; known: {EXPERIMENTS}")


def beyond_scenarios(case: BeyondCase) -> tuple[Scenario, Scenario]:
    """(lock-in, DC) scenarios of a BeyondCase."""
    lockin = load_scenario(repo_path(case.scenario))
    return lockin, dc_counterpart(lockin, case.dc_scenario)


def dc_counterpart(lockin: Scenario, dc_scenario: str = "") -> Scenario:
    """The DC side of a lock-in scenario: dc_scenario's file, or the same scenario
    read by the paper's DC chain (no target beacon, no relays)."""
    if dc_scenario:
        return load_scenario(repo_path(dc_scenario))
    return dataclasses.replace(lockin, receiver=Dc(), target_emitter="", relays=[])


def _beyond_sweeps(grid: PaperGrid):
    """(case name, "lockin" | "dc", SweepSpec) for each case of the beyond experiment,
    the lock-in side first."""
    e = grid.beyond
    for case in e.cases:
        for side, scenario in zip(("lockin", "dc"), beyond_scenarios(case)):
            yield case.name, side, SweepSpec(
                scenario=dataclasses.replace(scenario, duration_s=e.duration_s),
                rigs=[scenario.rig], starts=[], start_names=list(case.starts),
                episode_seeds=[int(s) for s in case.seeds])


def beyond_labels(grid: PaperGrid) -> dict:
    """episode key -> (case name, "lockin" | "dc") for the beyond experiment."""
    labels = {}
    for i, (name, side, spec) in enumerate(_beyond_sweeps(grid)):
        for episode in expand(spec, source=f"<paper grid {grid.name}: beyond [{i}]>"):
            labels[episode.key] = (name, side)
    return labels


def experiment_episodes(grid: PaperGrid, experiment: str) -> list[EpisodeSpec]:
    """The episodes of one experiment, in a fixed order; keys unique within it."""
    episodes = []
    for i, spec in enumerate(experiment_sweeps(grid, experiment)):
        episodes += expand(spec, source=f"<paper grid {grid.name}: {experiment} [{i}]>")
    keys = [e.key for e in episodes]
    if len(set(keys)) != len(keys):
        raise ValueError(f"paper grid {grid.name}: experiment {experiment} holds an "
                         "episode twice")
    return episodes


def example_episodes(grid: PaperGrid, experiment: str, episodes) -> dict:
    """group -> the episodes whose paths are drawn (deterministic, spread over the grid).

    Groups: the light source (light_field), the rig (num_pd), the scene file (nlos);
    for los one AIRA flight, whose servo log gives the power budget's duty.
    """
    def spread(items, k):
        if k <= 0 or not items:
            return []
        idx = np.unique(np.linspace(0, len(items) - 1, min(k, len(items))).round().astype(int))
        return [items[i] for i in idx]

    groups = {}
    if experiment == "light_field":
        for episode in episodes:
            groups.setdefault(episode.light_source, []).append(episode)
        return {g: spread(v, grid.light_field.examples) for g, v in groups.items()}
    if experiment == "num_pd":
        for episode in episodes:
            groups.setdefault(episode.scenario.rig, []).append(episode)
        return {g: spread(v, grid.num_pd.examples) for g, v in groups.items()}
    if experiment == "nlos":
        for episode in episodes:
            groups.setdefault(Path(episode.scenario.scene_file).name, []).append(episode)
        out = {}
        for g, v in groups.items():
            by_start = {}
            for episode in v:
                by_start.setdefault(episode.start_name, episode)
            firsts = list(by_start.values())
            out[g] = (firsts + [e for e in v if e not in firsts])[:grid.nlos.examples_per_env]
        return out
    if experiment == "los":
        aira = [e for e in episodes if e.scenario.rig == "aira"]
        return {"aira": aira[-1:]} if aira else {}
    return {}


def in_episode_order(rows: list[dict], episodes) -> list[dict]:
    """The rows sorted as their episodes are in the experiment (a results file holds
    them in the order they finished); rows of other episodes last, as they were."""
    position = {e.key: i for i, e in enumerate(episodes)}
    return sorted(rows, key=lambda row: position.get(row["key"], len(position)))
