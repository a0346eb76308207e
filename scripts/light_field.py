"""Heat map of the direct irradiance on a horizontal grid, with X/Y cross-sections.

    python scripts/light_field.py scenes/los_hall.yaml --height 1.1 --out map.png
    python scripts/light_field.py scenes/los_hall.yaml --height 0.5 --compare-sources

Like the AIRA paper's "measured light fields" figure (downward-facing photodiode). With
--compare-sources the scene's first emitter radiates as each of the paper's four light
sources in turn (ir_bulb, vcsel_no_lens, vcsel_lens1, vcsel_lens2), one column each.
"""

import argparse
import sys


from aira_drake.light.light_field import NORMAL_MODES, run_light_field
from aira_drake.typed_yaml import SceneError


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", help="scene YAML file")
    parser.add_argument("--height", type=float, required=True, help="grid height z, m")
    parser.add_argument("--normal", choices=NORMAL_MODES, default="down",
                        help="receiver facing -z (down) or horizontally toward the "
                        "station (side)")
    parser.add_argument("--extent", type=float, default=1.0,
                        help="half-width of the square grid around the station, m")
    parser.add_argument("--resolution", type=int, default=101, help="grid points per side")
    parser.add_argument("--out", default=None, help="PNG to write (default "
                        "light_field.png, or light_field_sources.png with --compare-sources)")
    parser.add_argument("--compare-sources", action="store_true",
                        help="compare the four paper light sources in this scene")
    args = parser.parse_args(argv)
    if args.extent <= 0 or args.resolution < 2:
        parser.error("--extent must be > 0 and --resolution >= 2")
    try:
        summary = run_light_field(args.scene, height_m=args.height, normal=args.normal,
                                  extent_m=args.extent, out=args.out,
                                  compare_sources=args.compare_sources,
                                  resolution=args.resolution)
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
