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

    python scripts/irradiance.py scenes/los_hall.yaml --at 3 0 1.1 --normal -1 0 0 \
        --photodiode [scenarios/x.yaml] [--data-rate 860] --json

prints what a photodiode of the scenario (default: the default Scenario's OPT101,
ADC, filters and receiver) reads there: the effective irradiance terms through its
filters and angular response (direct, reflected per order, daylight), "signal_v"
(mean output above dark), "output_v", "noise_v_rms" at the ADC's data rate,
"reading_v" (the ADC's code for the mean, in V), "lsb_v" and "data_rate_sps";
--data-rate overrides the ADC's rate.
"""

import argparse
import json
import sys


from aira_drake.light.light_field import DIRECT_ONLY, point_irradiance
from aira_drake.light.reflections.model import default_cache_dir
from aira_drake.scenario import Scenario, load_scenario
from aira_drake.sensing.point_reading import point_reading
from aira_drake.scene.loading import load_scene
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
    parser.add_argument("--photodiode", nargs="?", const="", default=None,
                        metavar="SCENARIO",
                        help="print a photodiode's reading instead, for the scenario file "
                             "given (its photodiode, ADC, filters; default: the default "
                             "scenario's)")
    parser.add_argument("--data-rate", type=float, default=None, metavar="SPS",
                        help="with --photodiode: the ADC's data rate, samples per s")
    args = parser.parse_args(argv)
    if args.data_rate is not None and args.photodiode is None:
        parser.error("--data-rate applies to --photodiode")
    if sum(c * c for c in args.normal) == 0.0:
        parser.error("--normal must have non-zero length")
    if args.reference and args.bounces == 0:
        parser.error("--reference gathers the reflections; --bounces 0 has none")
    if args.photodiode is not None:
        return _photodiode(args)
    try:
        scene = load_scene(args.scene)
        result = point_irradiance(
            scene, args.at, args.normal, fov_deg=args.fov_deg, bounces=args.bounces,
            method="reference" if args.reference else "fast",
            cache_dir=args.cache_dir or default_cache_dir())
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


def _photodiode(args) -> int:
    try:
        scenario = load_scenario(args.photodiode) if args.photodiode else Scenario()
        scenario.reflection_bounces = args.bounces
        result = point_reading(
            scenario, load_scene(args.scene), args.at, args.normal,
            method="reference" if args.reference else "fast",
            cache_dir=args.cache_dir or default_cache_dir(),
            data_rate_sps=args.data_rate)
    except (SceneError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
    else:
        orders = ", ".join(f"{e:.6g}" for e in result["reflected_w_m2"])
        print(f"signal {1e3 * result['signal_v']:.4g} mV, noise "
              f"{1e6 * result['noise_v_rms']:.3g} uV rms at {result['data_rate_sps']:g} SPS, "
              f"reading {result['reading_v']:.6g} V (LSB {1e6 * result['lsb_v']:.4g} uV); "
              f"effective irradiance direct {result['direct_w_m2']:.6g}, reflected "
              f"[{orders}], daylight {result['daylight_w_m2']:.6g}, total "
              f"{result['effective_irradiance_w_m2']:.6g} W/m^2")
    return 0


if __name__ == "__main__":
    sys.exit(main())
