"""Reproduces the AIRA paper's figures and writes the comparison report.

    python scripts/paper.py --quick                 # reduced grid -> results/paper-quick
    python scripts/paper.py --full                  # full grid    -> results/paper
    python scripts/paper.py --grid scenes/paper/quick.yaml --out out/p --only los,range

Stages run in order: light, light_field, num_pd, directions, los, range, nlos,
trajectories, figures, report. Episodes append to CSV files under the output
directory, so an interrupted run resumes where it stopped.
"""

import argparse
import sys
import time


from aira_drake.evaluation.paper.grids import REPO_ROOT, load_grid, named_grid
from systems.run.paper import STAGES, run_paper
from aira_drake.typed_yaml import SceneError


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--quick", action="store_true", help="scenes/paper/quick.yaml")
    which.add_argument("--full", action="store_true", help="scenes/paper/full.yaml")
    which.add_argument("--grid", help="a grid YAML file")
    parser.add_argument("--out", help="results directory (default results/paper-quick "
                        "or results/paper)")
    parser.add_argument("--only", help="comma-separated stages: " + ", ".join(STAGES))
    parser.add_argument("--workers", type=int, help="episode processes (default: the grid's)")
    args = parser.parse_args(argv)
    grid_file = named_grid("quick" if args.quick else "full") if not args.grid else args.grid
    default_out = "results/paper-quick" if args.quick else "results/paper"
    out = args.out or default_out
    stages = STAGES if not args.only else tuple(s.strip() for s in args.only.split(","))
    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        parser.error(f"unknown stage(s) {unknown}; known: {', '.join(STAGES)}")
    try:
        grid = load_grid(grid_file)
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        grid_name = str(grid_file.relative_to(REPO_ROOT))
    except (AttributeError, ValueError):
        grid_name = str(grid_file)
    which_flag = "--quick" if args.quick else "--full" if args.full else f"--grid {grid_name}"
    prefix = f"python scripts/paper.py {which_flag} --out {out}"
    start = time.perf_counter()
    run_paper(grid, out, stages=stages, workers=args.workers,
              command=" ".join(["python scripts/paper.py", *(argv or sys.argv[1:])]),
              grid_file=grid_name, command_prefix=prefix)
    print(f"paper {grid.name}: {time.perf_counter() - start:.0f} s; wrote {out}/report.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
