"""`make demo`: the default AIRA landing in the default hall, headless.

Writes out/demo_replay.html (Meshcat replay), out/demo_landing.png (trajectory and
readings), out/demo_episode.json and prints one summary line.
"""

import sys


from aira_drake.paths import REPO_ROOT
from aira_drake.scenario import Scenario
from systems.run.landing_job import run_landing_job


def main() -> int:
    out = REPO_ROOT / "out"
    scenario = Scenario(scene_file=str(REPO_ROOT / "scenes" / "los_hall.yaml"),
                        rig="aira", start=[3.0, 0.0, 1.1], start_yaw_deg=120.0, seed=1)
    result = run_landing_job(scenario, html_path=out / "demo_replay.html",
                             json_path=out / "demo_episode.json",
                             plot_path=out / "demo_landing.png")
    print(f"wrote {out / 'demo_replay.html'}, {out / 'demo_landing.png'}, "
          f"{out / 'demo_episode.json'}")
    return 0 if result.outcome == "landed" else 1


if __name__ == "__main__":
    sys.exit(main())
