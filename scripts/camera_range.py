"""The camera baseline's operating range: how far off the tag it is still detected.

    python scripts/camera_range.py [--scene scenes/los_hall.yaml] [--heights 0.5 1 1.5]

For each hover height (CoM above the tag) and for the directions ahead of, to the side
of and diagonal to the drone, the farthest horizontal tag offset at which the rendered
tag is detected (systems.sensors.camera_view.detection_range_m), next to the camera footprint's
half extent at that height. The paper: at 1 m the AprilTag baseline "fails past 0.6 m".
"""

import argparse
import math
import sys


from aira_drake.paths import REPO_ROOT
from aira_drake.sensing import camera as camera_lib
from aira_drake.scene.loading import load_scene


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scene", default=str(REPO_ROOT / "scenes" / "los_hall.yaml"))
    parser.add_argument("--heights", type=float, nargs="+", default=[0.5, 1.0, 1.5],
                        help="CoM heights above the tag, m")
    parser.add_argument("--width", type=int, default=camera_lib.DEFAULT_WIDTH_PX,
                        help="image width, px (4:3)")
    args = parser.parse_args(argv)
    from systems.sensors.camera_view import CameraView, detection_range_m

    view = CameraView(load_scene(args.scene), camera_lib.CameraParams(width_px=args.width))
    tan_across, tan_along = camera_lib.half_fov_tangents(view.params)
    diagonal = math.atan2(tan_across, tan_along)
    print("height_m  ahead_m  side_m  diagonal_m  (view half extent ahead x side at the tag)")
    for height in args.heights:
        ranges = [detection_range_m(view, height, bearing)
                  for bearing in (0.0, 0.5 * math.pi, diagonal)]
        across, along = camera_lib.ground_half_extent_m(view.params,
                                                        height + view.params.p_BC[2])
        print(f"{height:8.2f}  {ranges[0]:7.3f}  {ranges[1]:6.3f}  {ranges[2]:10.3f}"
              f"  ({along:.3f} x {across:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
