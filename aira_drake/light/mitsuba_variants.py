"""Which Mitsuba 3 variant renders our scenes (aira_drake.light.mitsuba_scene).

Mitsuba's variant is global to the process: set it with :func:`import_mitsuba` before
building a scene, and render in the variant the scene was built in
(:func:`mitsuba_for`). The adapter supports two:

- ``scalar_rgb``: one path at a time in C++, our emitter plugin called per vertex in
  Python; needs nothing but the wheel. The default, and what CI runs.
- ``llvm_ad_rgb``: every sample of a render at once, JIT-compiled by Dr.Jit's LLVM
  backend, the plugin written in Dr.Jit arrays (aira_drake.light.mitsuba_emitters_jit).
  About 10x faster on our scenes (2 cores: 1e5 samples x 4 seeds x 3 depths at two
  receivers of scenes/nlos_env4.yaml, 9 s against 99 s), and it agrees with scalar_rgb
  (same seeds: the same paths to float32; other seeds: within the standard error).
  It needs a libLLVM that selects the ``llvm.maximum`` intrinsic on x86:
  Debian 12's LLVM 15 aborts the process ("Cannot select fmaximum"), 14 is refused as
  too old, 19 works (apt-get install libllvm19; Dr.Jit finds it, or set
  DRJIT_LIBLLVM_PATH). :func:`llvm_variant_works` probes it in a child process.
"""

from __future__ import annotations

import functools

# The variants the adapter supports (see the module docstring).
MITSUBA_VARIANT = "scalar_rgb"
JIT_VARIANT = "llvm_ad_rgb"
SUPPORTED_VARIANTS = (MITSUBA_VARIANT, JIT_VARIANT)


def import_mitsuba(variant: str = MITSUBA_VARIANT):
    """The mitsuba module with `variant` set (ImportError if not installed).

    The variant is global to the process, and an object built in one variant cannot
    be used in another: build a scene and render it with one variant
    (:func:`mitsuba_for` sets the variant of an existing object back)."""
    if variant not in SUPPORTED_VARIANTS:
        raise ValueError(f"Mitsuba variant {variant!r}: the adapter supports "
                         + ", ".join(SUPPORTED_VARIANTS))
    import mitsuba as mi

    if mi.variant() != variant:
        mi.set_variant(variant)
    mi.set_log_level(mi.LogLevel.Error)  # not the sample-count rounding
    return mi


def active_mitsuba():
    """The mitsuba module with the variant already set, if a supported one, else
    MITSUBA_VARIANT: what the helpers below build with, inside mitsuba_scene_dict."""
    import mitsuba as mi

    return mi if mi.variant() in SUPPORTED_VARIANTS else import_mitsuba()


def variant_of(obj) -> str:
    """The supported variant whose classes `obj` (a scene, sensor, shape, emitter or
    integrator) belongs to."""
    import sys

    for variant in SUPPORTED_VARIANTS:
        m = sys.modules.get(f"mitsuba.{variant}")
        if m is not None and isinstance(
                obj, (m.Scene, m.Sensor, m.Shape, m.Emitter, m.Integrator)):
            return variant
    raise ValueError(f"{obj!r} is not an object of a supported Mitsuba variant")


def mitsuba_for(obj):
    """The mitsuba module with the variant of `obj` set."""
    return import_mitsuba(variant_of(obj))


# The subprocess that llvm_variant_works runs: a small room with a box and our
# emitter, rendered to depth 3 (a failing LLVM aborts the process, hence a child).
_LLVM_PROBE = """
from aira_drake.light import mitsuba_scene as ms
from aira_drake.scene import schema as sc
scene = sc.Scene(room=sc.Room(min=[0, 0, 0], max=[3, 2, 2]),
                 boxes=[sc.Box(center=[2.0, 1.0, 0.3], size=[0.4, 0.4, 0.6])],
                 emitters=[sc.Emitter(position=[1.0, 1.0, 0.05], direction=[0, 0, 1],
                                      pattern=sc.Lambertian(order=1.0))])
mi = ms.import_mitsuba(ms.JIT_VARIANT)
s = ms.load_mitsuba_scene(scene, [([1.5, 1.0, 1.0], [0, 0, -1])], variant=ms.JIT_VARIANT)
integrator = mi.load_dict({"type": "path", "max_depth": 3, "hide_emitters": True})
value = float(mi.render(s, sensor=s.sensors()[0], integrator=integrator, spp=256).numpy().ravel()[0])
assert value > 0.0, value
print("ok")
"""


@functools.cache
def llvm_variant_works() -> bool:
    """Whether JIT_VARIANT renders our scenes here (once per process, in a child
    process of a few seconds: a libLLVM that cannot compile the kernels aborts)."""
    import os
    import subprocess
    import sys

    from aira_drake.paths import REPO_ROOT

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(REPO_ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    try:
        done = subprocess.run([sys.executable, "-c", _LLVM_PROBE], env=env,
                              capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0 and done.stdout.strip().endswith("ok")


def fastest_variant() -> str:
    """JIT_VARIANT where it works here, else MITSUBA_VARIANT."""
    return JIT_VARIANT if llvm_variant_works() else MITSUBA_VARIANT
