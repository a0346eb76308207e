"""The reflections' fast path against the reference gather at random free-space
receivers (issue 11: 3 % rms, 8 % max at >= 0.1 m from any surface).

    python scripts/fast_path_error.py scenes/nlos_env4.yaml [more scenes] \
        [--receivers 300] [--seed 1] [--json out.json]
    python scripts/fast_path_error.py scenes/nlos_env4.yaml --nodes 60 \
        --node-rays 2048 8192     # the volume nodes' own gather against the reference
"""

import argparse
import json

import numpy as np

from aira_drake.evaluation.fast_path_error import (fast_path_error, free_space_receivers,
                                                   node_quadrature_error)
from aira_drake.evaluation.mitsuba_comparison import with_lambertian_emitters
from aira_drake.light.emitters import emitters_from_scene
from aira_drake.light.reflections.model import default_cache_dir
from aira_drake.light.reflections.settings import ReflectionSettings
from aira_drake.light.scene_reflections import scene_reflections
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.loading import load_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+", help="scene YAML files")
    parser.add_argument("--receivers", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--clearance-m", type=float, default=0.1)
    parser.add_argument("--json", default=None, help="write the results to this file")
    parser.add_argument("--lambertian-order", type=float, default=None,
                        help="replace each emitter's pattern by a Lambertian of this order "
                             "(as compare_mitsuba.py does for the Mitsuba references)")
    parser.add_argument("--power-w", type=float, default=1.0,
                        help="W per emitter with --lambertian-order")
    parser.add_argument("--nodes", type=int, default=0,
                        help="instead: re-gather this many random volume nodes and compare "
                             "them with the reference at random normals (the nodes' own "
                             "quadrature error, before any interpolation)")
    parser.add_argument("--node-rays", type=int, nargs="+", default=[2048],
                        help="rays per node gather for --nodes (the volume's: 2048)")
    args = parser.parse_args()
    out = {}
    for path in args.scenes:
        scene = load_scene(path)
        if args.lambertian_order is not None:
            scene = with_lambertian_emitters(scene, args.lambertian_order, args.power_w)
        geometry = SceneGeometry.from_scene(scene)
        model = scene_reflections(geometry, emitters_from_scene(scene),
                                  ReflectionSettings().bounces, cache_dir=default_cache_dir())
        if args.nodes:
            node = node_quadrature_error(model, args.nodes, np.random.default_rng(args.seed),
                                         tuple(args.node_rays))
            for row in node.summary():
                for kind, tag in (("binned", ""), ("unbinned", "_unbinned")):
                    print(f"{path}: {args.nodes} nodes, {row['rays']} rays, {kind}: "
                          f"first bounce rms {100 * row[f'first_bounce{tag}_rms']:.1f} %, "
                          f"max {100 * row[f'first_bounce{tag}_max_abs']:.1f} %; bounces "
                          f"summed rms {100 * row[f'total{tag}_rms']:.1f} %, max "
                          f"{100 * row[f'total{tag}_max_abs']:.1f} %")
            out[path] = {"nodes": args.nodes, "seed": args.seed, "rows": node.summary()}
            continue
        p, n = free_space_receivers(geometry, args.receivers,
                                    np.random.default_rng(args.seed),
                                    clearance_m=args.clearance_m)
        err = fast_path_error(model, p, n)
        print(f"{path}: {args.receivers} receivers, rms {100 * err.rms:.1f} %, "
              f"max {100 * err.max_abs:.1f} %, 95th percentile "
              f"{100 * np.percentile(np.abs(err.relative), 95):.1f} %")
        for w in err.worst(3):
            print(f"   {w['point_m']} n {w['normal']}: {100 * w['relative_error']:+.1f} %")
        out[path] = {"receivers": args.receivers, "seed": args.seed, "rms": err.rms,
                     "max_abs": err.max_abs, "worst": err.worst(10)}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
