"""Benchmarks, on one core (systems.run.benchmarks says what each measures).

    python scripts/bench.py [--repeats 3] [--json out/bench.json]

The batch throughput (an 18-episode LOS sweep on 1 and 2 worker processes) runs
first, on every core the process may use; `--sweep-only` runs just it. Then the real-time
factor of the default landing, an NLOS episode and the camera baseline, each beside
that of its own vehicle alone (no light, sensors or guidance) and their ratio, and the
reflections' precomputation and gather error, pinned to one core
(`--reflections-only` runs just these).
"""

import argparse
import sys

from systems.run.benchmarks import run_benchmarks


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="also write the results here")
    parser.add_argument("--all-cores", action="store_true",
                        help="do not pin the process to one core")
    parser.add_argument("--sweep-only", action="store_true",
                        help="only the sweep throughput benchmark")
    parser.add_argument("--reflections-only", action="store_true",
                        help="only the reflections' precomputation and gather benchmark")
    args = parser.parse_args(argv)
    if args.sweep_only and args.reflections_only:
        parser.error("--sweep-only and --reflections-only exclude each other")
    run_benchmarks(repeats=args.repeats, sweep_only=args.sweep_only,
                   reflections_only=args.reflections_only,
                   one_core=not args.all_cores, json_path=args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
