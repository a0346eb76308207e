"""Run a sweep of landing episodes: python scripts/sweep.py SPEC.yaml --out results.csv

Every finished episode is appended to the results file at once; run the same command
again after an interruption and only the missing episodes run.
"""

import argparse
import sys

from aira_drake.evaluation.results import ResultsFileError
from aira_drake.typed_yaml import SceneError


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("spec", help="sweep YAML (fields of "
                        "aira_drake.evaluation.sweep_spec.SweepSpec)")
    parser.add_argument("--out", required=True, help="results CSV, appended to")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes (default 2; 0: run in this process)")
    parser.add_argument("--dask-scheduler", metavar="ADDRESS",
                        help="run on this Dask scheduler (tcp://host:8786) instead")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--dry-run", action="store_true",
                        help="print how many episodes the grid holds and how many are missing")
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    from systems.run.batch import count_missing, run_sweep

    try:
        if args.dry_run:
            total, missing = count_missing(args.spec, args.out)
            print(f"{total} episodes, {missing} missing from {args.out}")
            return 0
        summary = run_sweep(args.spec, args.out, workers=args.workers,
                            dask_scheduler=args.dask_scheduler, progress=not args.quiet)
    except (SceneError, ResultsFileError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted; the finished episodes are in {args.out}, run the same command "
              "again to resume", file=sys.stderr)
        return 130
    print(summary.summary_line())
    for key, error in summary.failed:
        print(f"failed: {key}\n{error}", file=sys.stderr)
    return 1 if summary.failed else 0


if __name__ == "__main__":
    sys.exit(main())
