"""Our diffuse reflections against Mitsuba 3, per receiver and bounce order.

    python scripts/compare_mitsuba.py scenes/nlos_env4.yaml --receivers env4_far_room \\
        --lambertian-order 1 --power-w 1 --bounces 3 --samples 1000000 --seeds 8 \\
        --json out/mitsuba_env4.json

For each receiver (a preset of aira_drake.evaluation.mitsuba_comparison, or a YAML file
``receivers: [{name, position: [x, y, z], normal: [nx, ny, nz]}]``): Mitsuba's
reflected irradiance per order with its standard error over the seeds, our reference
gather's and our fast path's, and their relative errors.

With ``--save-reference tests/data/mitsuba/CASE.json`` it renders Mitsuba only, adding
seeds at each receiver until the standard error is at most --target-se of the first
bounce and of the bounce sum, and writes a stored reference
(aira_drake.evaluation.mitsuba_references; each file holds the command that
regenerates it).

--variant: llvm_ad_rgb is ~10x faster than scalar_rgb on our scenes but needs a libLLVM
that compiles Dr.Jit's kernels (LLVM 19 works; Debian 12's default 14 and 15 do not:
apt-get install libllvm19, or DRJIT_LIBLLVM_PATH); the default, auto, takes it where a
probe render succeeds and scalar_rgb otherwise. Needs the ``mitsuba`` package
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
    parser.add_argument("--samples", type=int, default=None,
                        help="Mitsuba samples per render and seed (default 1e5; 2^18 "
                             "with --save-reference)")
    parser.add_argument("--seeds", type=int, default=None,
                        help="independent seeds (default 8; with --save-reference the "
                             "first seeds, 16)")
    parser.add_argument("--lambertian-order", type=float, default=None,
                        help="replace every emitter's pattern by a Lambertian of this order")
    parser.add_argument("--power-w", type=float, default=1.0,
                        help="W per emitter with --lambertian-order (default 1)")
    parser.add_argument("--variant", default="auto",
                        choices=["auto", "scalar_rgb", "llvm_ad_rgb"],
                        help="Mitsuba variant (default auto: llvm_ad_rgb where it works "
                             "here, else scalar_rgb)")
    parser.add_argument("--json", default=None, help="write the comparison to this file")
    parser.add_argument("--save-reference", default=None, metavar="FILE",
                        help="render Mitsuba only, to --target-se, and write a stored "
                             "reference (a file in the repository)")
    parser.add_argument("--case", default=None,
                        help="case name of the stored reference (default: FILE's stem)")
    parser.add_argument("--target-se", type=float, default=None,
                        help="with --save-reference: relative standard error to reach "
                             "(default 0.003)")
    parser.add_argument("--max-seeds", type=int, default=None,
                        help="with --save-reference: most seeds per receiver (default 512)")
    args = parser.parse_args(argv)
    reference = args.save_reference is not None
    if not reference and (args.case or args.target_se or args.max_seeds):
        parser.error("--case, --target-se and --max-seeds go with --save-reference")
    if reference and args.json:
        parser.error("--json and --save-reference are exclusive")
    try:
        import mitsuba  # noqa: F401
    except ImportError:
        print("error: the mitsuba package is not installed (pip install mitsuba)",
              file=sys.stderr)
        return 2
    from aira_drake.evaluation import mitsuba_references as refs
    from aira_drake.light import mitsuba_scene

    samples = args.samples or (refs.DEFAULT_SAMPLES if reference else 100000)
    seeds = args.seeds or (refs.DEFAULT_SEEDS if reference else 8)
    if args.bounces < 1 or samples < 1 or seeds < 2:
        parser.error("need --bounces >= 1, --samples >= 1 and --seeds >= 2")
    variant = mitsuba_scene.fastest_variant() if args.variant == "auto" else args.variant
    try:
        if reference:
            print(f"{args.scene}: Mitsuba {variant}, {samples} samples per render, "
                  f"seeds from {seeds} until the standard error is "
                  f"{100 * (args.target_se or refs.TARGET_RELATIVE_SE):g} %")
            stored = refs.render_reference(
                args.scene, args.receivers, args.save_reference, case=args.case,
                bounces=args.bounces, samples=samples, seeds=seeds,
                max_seeds=args.max_seeds or refs.DEFAULT_MAX_SEEDS,
                target_relative_se=args.target_se or refs.TARGET_RELATIVE_SE,
                lambertian_order=args.lambertian_order, power_w=args.power_w,
                variant=variant)
            refs.save_reference(stored, args.save_reference)
            print(f"wrote {args.save_reference} ({stored['wall_s']:.0f} s of renders)")
        else:
            run(args.scene, receivers=args.receivers, bounces=args.bounces,
                samples=samples, seeds=seeds, json_out=args.json,
                lambertian_order=args.lambertian_order, power_w=args.power_w,
                variant=variant)
    except (SceneError, ValueError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
