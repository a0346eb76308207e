"""Irradiance at one point of a scene, for an ideal cosine receiver.

    python scripts/irradiance.py scenes/los_hall.yaml --at 0.5 0 1.1 --normal 0 0 -1 --json

prints {"direct_w_m2": ..., "reflected_w_m2": [order 1, ..., order K], "total_w_m2":
direct + sum of the orders, "bounces": K, "method": ...}. By default K = 3 diffuse
reflection orders (aira_drake.light.reflections.model) join the direct light, gathered
by the fast path, the irradiance volume the landing simulation's photodiodes read
("method": "fast"); --reference gives the brute-force gather over every patch instead
("method": "reference"); --bounces 0 gives the direct light alone ("reflected_w_m2": [],
"method": "direct_only"). The reflections need a per-scene precomputation (under a
minute for los_hall), cached in --cache-dir (default .cache/reflections in the
repository) and keyed by the scene's content.
"""

import argparse
import json
import sys


from aira_drake.light.light_field import DIRECT_ONLY, point_irradiance
from aira_drake.light.reflections.model import default_cache_dir
from aira_drake.scene.loading import load_scene, scene_content_hash
from aira_drake.typed_yaml import SceneError


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", help="scene YAML file")
    parser.add_argument("--at", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                        help="receiver position, m, world frame")
    parser.add_argument("--normal", nargs=3, type=float, required=True,
                        metavar=("NX", "NY", "NZ"), help="receiver normal, world frame")
    parser.add_argument("--bounces", type=int, default=3,
                        help="diffuse reflection orders K (default 3; 0: direct light only)")
    parser.add_argument("--reference", action="store_true",
                        help="gather the reflections by brute force over every patch "
                             "instead of the flight's fast path (the irradiance volume)")
    parser.add_argument("--cache-dir", default=None,
                        help="reflection precomputation cache (default "
                             ".cache/reflections in the repository)")
    parser.add_argument("--fov-deg", type=float, default=90.0,
                        help="receiver field of view, deg from the normal")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if sum(c * c for c in args.normal) == 0.0:
        parser.error("--normal must have non-zero length")
    if args.reference and args.bounces == 0:
        parser.error("--reference gathers the reflections; --bounces 0 has none")
    try:
        scene = load_scene(args.scene)
        result = point_irradiance(
            scene, args.at, args.normal, fov_deg=args.fov_deg, bounces=args.bounces,
            method="reference" if args.reference else "fast",
            cache_dir=args.cache_dir or default_cache_dir(),
            scene_hash=scene_content_hash(args.scene) if args.bounces > 0 else None)
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
    else:
        orders = ", ".join(f"{e:.6g}" for e in result["reflected_w_m2"])
        how = {"fast": f"{args.bounces} bounces, fast path",
               "reference": f"{args.bounces} bounces, brute-force reference gather",
               DIRECT_ONLY: "direct light only"}[result["method"]]
        print(f"direct {result['direct_w_m2']:.6g} W/m^2, reflected [{orders}] W/m^2, "
              f"total {result['total_w_m2']:.6g} W/m^2 at {args.at} m, normal {args.normal} "
              f"({how})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
