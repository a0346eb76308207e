"""Reproduces the AIRA paper's figures and writes the comparison report.

    python scripts/paper.py --quick                 # reduced grid -> results/paper-quick
    python scripts/paper.py --full                  # full grid    -> results/paper
    python scripts/paper.py --grid scenes/paper/quick.yaml --out out/p --only los,range

Stages run in order: light, light_field, num_pd, directions, los, range, nlos, beyond,
trajectories, figures, report. Each experiment is a sweep appending to a CSV under
the output directory, so an interrupted run resumes where it stopped.
"""

import argparse
import sys
import time

from aira_drake.evaluation.paper.grids import named_grid
from aira_drake.evaluation.results import ResultsFileError
from aira_drake.typed_yaml import SceneError
from systems.run.paper import STAGES, PaperRunError, parse_stages, run_paper_command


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
    parser.add_argument("--dask-scheduler", metavar="ADDRESS",
                        help="run the episodes on this Dask scheduler (tcp://host:8786)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        stages = parse_stages(args.only)
    except ValueError as e:
        parser.error(str(e))
    grid_flag = "--quick" if args.quick else "--full" if args.full else ""
    grid_file = args.grid or named_grid("quick" if args.quick else "full")
    out = args.out or ("results/paper-quick" if args.quick else "results/paper")
    start = time.perf_counter()
    try:
        manifest = run_paper_command(
            grid_file, out, grid_flag=grid_flag, arguments=argv or sys.argv[1:],
            stages=stages, workers=args.workers, dask_scheduler=args.dask_scheduler,
            progress=not args.quiet)
    except (SceneError, ResultsFileError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except PaperRunError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"interrupted; the finished episodes are in {out}/episodes, run the same "
              "command again to resume", file=sys.stderr)
        return 130
    print(f"paper {manifest['grid']}: {time.perf_counter() - start:.0f} s; "
          f"wrote {out}/report.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
