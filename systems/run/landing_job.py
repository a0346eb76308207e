"""The landing job behind scripts/land.py and `make demo`: run, report, write files."""

import sys
from pathlib import Path

from aira_drake.evaluation.plots import plot_episode
from aira_drake.guidance import rigs
from aira_drake.guidance.law_interface import law_phase_names
from aira_drake.scenario import Scenario
from systems.run.episode_runner import simulate_episode


def run_landing_job(scenario: Scenario, *, meshcat: bool = False, realtime_rate: float = 0.0,
                    html_path=None, json_path=None, plot_path=None, out=sys.stdout):
    """Runs one episode, prints the summary line and writes the requested files."""
    viewer = None
    if meshcat or html_path:
        from pydrake.geometry import Meshcat

        viewer = Meshcat()
        if meshcat:
            print(f"Meshcat: {viewer.web_url()}", file=out)
    result, logs = simulate_episode(scenario, meshcat=viewer, html_path=html_path,
                                    realtime_rate=realtime_rate)
    print(result.summary_line(), file=out)
    for path in (html_path, json_path, plot_path):
        if path:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
    if json_path:
        result.write_json(json_path)
    if plot_path:
        from aira_drake.scenario import load_scenario_scene

        rig = rigs.make_rig(scenario.rig)
        plot_episode(logs, result, law_phase_names(rig.law), [m.name for m in rig.mounts],
                     plot_path, station=load_scenario_scene(scenario).station)
    return result
