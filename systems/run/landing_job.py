"""The landing job behind scripts/land.py and `make demo`: run, report, write files."""

import sys
from pathlib import Path

from aira_drake.evaluation.plots import plot_episode
from aira_drake.guidance import rigs
from aira_drake.guidance.law_interface import law_phase_names
from aira_drake.scenario import Scenario
from aira_drake.typed_yaml import SceneError
from systems.run.episode_runner import simulate_episode


def run_landing_job(scenario: Scenario, *, meshcat: bool = False, realtime_rate: float = 0.0,
                    html_path=None, json_path=None, plot_path=None, out=sys.stdout):
    """Runs one episode, prints the summary line and writes the requested files."""
    prepare_output_files({"--html": html_path, "--json": json_path, "--plot": plot_path})
    viewer = None
    if meshcat or html_path:
        from pydrake.geometry import Meshcat

        viewer = Meshcat()
        if meshcat:
            print(f"Meshcat: {viewer.web_url()}", file=out)
    result, logs = simulate_episode(scenario, meshcat=viewer, html_path=html_path,
                                    realtime_rate=realtime_rate)
    print(result.summary_line(), file=out)
    if json_path:
        result.write_json(json_path)
    if plot_path:
        from aira_drake.scenario import load_scenario_scene

        rig = rigs.resolve_rig(scenario.rig)
        plot_episode(logs, result, law_phase_names(rig.law), [m.name for m in rig.mounts],
                     plot_path, station=load_scenario_scene(scenario).station)
    return result


def prepare_output_files(paths: dict) -> None:
    """Creates the folders of the files to be written, before the episode flies: a path
    that cannot be written is refused at once, not after the flight. `paths` maps the
    land.py option that the error names to a path, or to None for a file not asked for.
    Raises SceneError (option, path, why)."""
    for option, path in paths.items():
        if not path:
            continue
        path = Path(path)
        if path.is_dir():
            raise SceneError(option, str(path), "is a directory; expected a file name")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            files = [p for p in (path.parent, *path.parent.parents) if p.is_file()]
            why = f"{files[0]} is a file" if files else e.strerror
            raise SceneError(option, str(path), f"cannot create its directory: {why}") from None
