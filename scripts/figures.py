"""Redraws the paper figures (PNG, one per figure) of a results directory, from its
files alone (no episode is flown).

    python scripts/figures.py results/paper-quick
"""

import argparse
import sys

from aira_drake.evaluation.paper.figures import make_figures
from aira_drake.evaluation.paper.results_dir import grid_for_results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="directory written by scripts/paper.py")
    args = parser.parse_args(argv)
    try:
        grid, _ = grid_for_results(args.results)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for path in make_figures(grid, args.results):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
