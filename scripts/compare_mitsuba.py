"""Our diffuse reflections against Mitsuba 3, per receiver and bounce order.

    python scripts/compare_mitsuba.py scenes/nlos_env4.yaml --receivers env4_far_room \
        --lambertian-order 1 --power-w 1 --bounces 3 --samples 1000000 --seeds 8 \
        --json out/mitsuba_env4.json

For each receiver (a preset of aira_drake.evaluation.mitsuba_comparison, or a YAML file
``receivers: [{name, position: [x, y, z], normal: [nx, ny, nz]}]``): Mitsuba's
reflected irradiance per order with its standard error over the seeds, our reference
gather's and our fast path's, and their relative errors. Needs the ``mitsuba`` package
(pip install -e '.[test]').
"""

import argparse
import sys

from aira_drake.evaluation.mitsuba_comparison import RECEIVER_PRESETS, run
from aira_drake.typed_yaml import SceneError


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", help="scene YAML file")
    parser.add_argument("--receivers", required=True,
                        help="receivers YAML file or a preset: " + ", ".join(RECEIVER_PRESETS))
    parser.add_argument("--bounces", type=int, default=3, help="reflection orders (default 3)")
    parser.add_argument("--samples", type=int, default=100000,
                        help="Mitsuba samples per render and seed (default 1e5)")
    parser.add_argument("--seeds", type=int, default=8, help="independent seeds (default 8)")
    parser.add_argument("--lambertian-order", type=float, default=None,
                        help="replace every emitter's pattern by a Lambertian of this order")
    parser.add_argument("--power-w", type=float, default=1.0,
                        help="W per emitter with --lambertian-order (default 1)")
    parser.add_argument("--json", default=None, help="write the comparison to this file")
    args = parser.parse_args(argv)
    if args.bounces < 1 or args.samples < 1 or args.seeds < 2:
        parser.error("need --bounces >= 1, --samples >= 1 and --seeds >= 2")
    try:
        import mitsuba  # noqa: F401
    except ImportError:
        print("error: the mitsuba package is not installed (pip install mitsuba)",
              file=sys.stderr)
        return 2
    try:
        run(args.scene, receivers=args.receivers, bounces=args.bounces,
            samples=args.samples, seeds=args.seeds, json_out=args.json,
            lambertian_order=args.lambertian_order, power_w=args.power_w)
    except (SceneError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
