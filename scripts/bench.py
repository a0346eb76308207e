"""Benchmarks: real-time factor of the default landing, on one core.

    python scripts/bench.py [--repeats 3] [--json out/bench.json]

Prints the median (and range) of simulated seconds per wall second over the repeats,
with the simulation loop timed alone (diagram set-up is reported separately).
"""

import argparse
import json
import os
import statistics
import sys

import _paths  # noqa: F401

from aira_drake.scenario import Scenario
from systems.episode_runner import run_episode


def default_landing_scenario(seed: int) -> Scenario:
    """The `make demo` landing: AIRA rig, los_hall, 3 m away at 1.1 m."""
    return Scenario(scene_file=str(_paths.REPO_ROOT / "scenes" / "los_hall.yaml"),
                    rig="aira", start=[3.0, 0.0, 1.1], start_yaw_deg=120.0, seed=seed)


def bench_default_landing(repeats: int) -> dict:
    runs = [run_episode(default_landing_scenario(seed=1 + i)) for i in range(repeats)]
    factors = [r.real_time_factor for r in runs]
    return {
        "name": "default landing (aira, los_hall, 3 m, 1.1 m)",
        "repeats": repeats,
        "outcomes": [r.outcome for r in runs],
        "sim_time_s": [round(r.sim_time_s, 2) for r in runs],
        "wall_time_s": [round(r.wall_time_s, 3) for r in runs],
        "setup_time_s_median": round(statistics.median(r.setup_time_s for r in runs), 3),
        "real_time_factor_median": round(statistics.median(factors), 1),
        "real_time_factor_min": round(min(factors), 1),
        "real_time_factor_max": round(max(factors), 1),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="also write the results here")
    parser.add_argument("--all-cores", action="store_true",
                        help="do not pin the process to one core")
    args = parser.parse_args(argv)
    if not args.all_cores and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    results = [bench_default_landing(args.repeats)]
    for r in results:
        print(f"{r['name']}: {r['real_time_factor_median']}x real time (median of "
              f"{r['repeats']}, range {r['real_time_factor_min']}-"
              f"{r['real_time_factor_max']}), set-up {r['setup_time_s_median']} s, "
              f"outcomes {r['outcomes']}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
