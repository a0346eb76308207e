"""Write a scene from a Gazebo (SDFormat) world: python scripts/import_sdf.py WORLD.sdf --out scene.yaml

The world's static geometry becomes the scene's boxes and meshes, its ground plane the
floor (systems/plant/sdf_world.py, docs/scenes.md). What is not converted is printed
and written at the top of the scene file.
"""

import argparse
import sys

from aira_drake.typed_yaml import SceneError


def _model_reflectance(items) -> dict:
    out = {}
    for item in items or []:
        name, _, value = item.partition("=")
        try:
            out[name] = float(value)
        except ValueError:
            raise SceneError("--model-reflectance", "", f"expected NAME=R with R a number, "
                             f"got {item!r}") from None
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("world", help="an SDF world or model file")
    parser.add_argument("--out", required=True, help="the scene file to write (must not exist)")
    parser.add_argument("--geometry", choices=("collision", "visual"), default="collision",
                        help="which of each link's geometries to take (default collision)")
    parser.add_argument("--reflectance", type=float, default=0.5,
                        help="diffuse reflectance of every obstacle, 0..1 (default 0.5)")
    parser.add_argument("--model-reflectance", action="append", metavar="MODEL=R",
                        help="a model's own reflectance (repeatable)")
    parser.add_argument("--floor-reflectance", type=float, default=0.3,
                        help="the floor's diffuse reflectance (default 0.3)")
    parser.add_argument("--station", nargs=2, type=float, metavar=("X", "Y"),
                        help="put the landing station and its IR bulb here (m, the SDF's frame)")
    args = parser.parse_args(argv)
    from systems.plant.sdf_world import import_sdf, write_scene

    try:
        imported = import_sdf(args.world, geometry=args.geometry, reflectance=args.reflectance,
                              model_reflectance=_model_reflectance(args.model_reflectance),
                              floor_reflectance=args.floor_reflectance,
                              station_xy=args.station)
        out = write_scene(imported, args.out)
    except (SceneError, ValueError, FileExistsError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for line in imported.notes:
        print(line)
    print(f"wrote {out}: {len(imported.scene['boxes'])} boxes, "
          f"{len(imported.scene['meshes'])} meshes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
