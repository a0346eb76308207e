"""Writes report.md (paper against simulation, figures, sensing power) for a results
directory, from its files alone (no episode is flown).

    python scripts/report.py results/paper-quick
"""

import argparse
import sys

from aira_drake.evaluation.paper.report import write_report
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
    print(f"wrote {write_report(grid, args.results)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
