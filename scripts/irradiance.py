"""Direct irradiance at one point of a scene, for an ideal cosine receiver.

    python scripts/irradiance.py scenes/los_hall.yaml --at 0.5 0 1.1 --normal 0 0 -1 --json

prints {"direct_w_m2": ..., "reflected_w_m2": [], "total_w_m2": ...}. Reflections
(--bounces > 0) are not implemented yet and exit with status 2.
"""

import argparse
import json
import sys

import _paths  # noqa: F401  (repo root on sys.path)

from aira_drake.light_field import point_irradiance
from aira_drake.scene import SceneError, load_scene


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", help="scene YAML file")
    parser.add_argument("--at", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                        help="receiver position, m, world frame")
    parser.add_argument("--normal", nargs=3, type=float, required=True,
                        metavar=("NX", "NY", "NZ"), help="receiver normal, world frame")
    parser.add_argument("--bounces", type=int, default=0,
                        help="diffuse reflection orders (not implemented yet: 0 only)")
    parser.add_argument("--fov-deg", type=float, default=90.0,
                        help="receiver field of view, deg from the normal")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if sum(c * c for c in args.normal) == 0.0:
        parser.error("--normal must have non-zero length")
    try:
        scene = load_scene(args.scene)
        result = point_irradiance(scene, args.at, args.normal, fov_deg=args.fov_deg,
                                  bounces=args.bounces)
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (NotImplementedError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
    else:
        print(f"direct {result['direct_w_m2']:.6g} W/m^2, total {result['total_w_m2']:.6g} "
              f"W/m^2 at {args.at} m, normal {args.normal}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
