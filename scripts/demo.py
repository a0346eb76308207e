"""`make demo`: the default AIRA landing in the default hall, headless.

Flies scenes/scenarios/default_landing.yaml and writes out/demo_replay.html (Meshcat
replay), out/demo_landing.png (trajectory and readings), out/demo_episode.json and
prints one summary line.
"""

import sys

from aira_drake.paths import DEMO_SCENARIO_FILE, REPO_ROOT
from aira_drake.scenario import load_scenario
from systems.run.landing_job import run_landing_job


def main() -> int:
    out = REPO_ROOT / "out"
    result = run_landing_job(load_scenario(DEMO_SCENARIO_FILE),
                             html_path=out / "demo_replay.html",
                             json_path=out / "demo_episode.json",
                             plot_path=out / "demo_landing.png")
    print(f"wrote {out / 'demo_replay.html'}, {out / 'demo_landing.png'}, "
          f"{out / 'demo_episode.json'}")
    return 0 if result.outcome == "landed" else 1


if __name__ == "__main__":
    sys.exit(main())
