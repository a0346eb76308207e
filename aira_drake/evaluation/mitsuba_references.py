"""Stored Mitsuba references: Mitsuba's reflected irradiance per bounce at named
receivers of a project scene, rendered once and kept as JSON (tests/data/mitsuba/),
so that tests can hold our light transport to it without rendering.

``scripts/compare_mitsuba.py SCENE --receivers PRESET --save-reference FILE`` writes
one (:func:`render_reference`, :func:`save_reference`); the file holds the case name,
the scene file (repository-relative) and its content hash, the emitter replacement,
each receiver's name, point and normal with its bounce 1..K mean and standard error
over the seeds, the samples and seeds, the Mitsuba version and variant, and the command
that regenerates it. tests/core/test_light_vs_mitsuba.py reads them
(:func:`load_reference`).

Precision: each receiver gets seeds until Mitsuba's standard error is at most
``target_relative_se`` of its first bounce and of its bounce 1..K sum (default 0.3 %,
an order below the 3 % and 5 % the tests allow). Samples per render stay at 2^18 by
default: the film sums a render's samples in float32, which biases a render of N
samples low by (1 .. 4)e-10 N relative (measured on the first bounce over a plane,
tests/core/test_mitsuba_reference.py's closed form: -1.4e-4 at 1e6 samples in
llvm_ad_rgb, -3.6e-4 in scalar_rgb; -2.5e-5 and -5e-5 at 2.5e5, of which -1e-5 is the
receiver's offset), so more precision comes from more seeds, not more samples per
render.

Frames: world W, z up, metres; irradiance W/m^2.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import shlex
import time
from pathlib import Path

import numpy as np

from aira_drake.evaluation import mitsuba_comparison as mc
from aira_drake.light import mitsuba_scene
from aira_drake.paths import REPO_ROOT
from aira_drake.scene.loading import load_scene, scene_content_hash

# Relative standard error a stored reference must reach at every receiver, for the
# first bounce and the bounce 1..K sum: an order below the tests' 3 % and 5 %.
TARGET_RELATIVE_SE = 0.003
# Samples per render and seed: 512 x 512 multijitter strata (no rounding), where the
# film's float32 sum costs ~3e-5 relative (see the module docstring).
DEFAULT_SAMPLES = 2**18
DEFAULT_SEEDS = 16  # seeds to start with (the standard error's estimate: +-18 %)
DEFAULT_MAX_SEEDS = 512  # a receiver needing more fails rather than runs for hours
REFERENCE_FORMAT_VERSION = 1


def repository_relative(path) -> str:
    """`path` relative to the repository root, in POSIX form (ValueError outside)."""
    resolved = Path(path).resolve()
    try:
        return resolved.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        raise ValueError(f"{path}: a stored reference needs a file inside the "
                         f"repository") from None


def _merge(a: mc.BounceIrradiance, b: mc.BounceIrradiance) -> mc.BounceIrradiance:
    if a.samples != b.samples or a.variant != b.variant:
        raise ValueError("cannot merge renders of different samples or variants")
    return mc.BounceIrradiance(np.concatenate([a.per_seed_w_m2, b.per_seed_w_m2]),
                               a.samples, a.wall_s + b.wall_s, a.variant)


def _worst_relative_se(r: mc.BounceIrradiance) -> float:
    """The larger of SE / mean for the first bounce and for the bounce sum (inf where
    a mean is not positive)."""
    total, total_se = r.total_w_m2()
    first, first_se = float(r.mean_w_m2[0]), float(r.standard_error_w_m2[0])
    if first <= 0.0 or total <= 0.0:
        return math.inf
    return max(first_se / first, total_se / total)


def render_to_precision(mi_scene, sensor_index: int, bounces: int, *, samples: int,
                        seeds: int, max_seeds: int, target_relative_se: float
                        ) -> mc.BounceIrradiance:
    """mitsuba_comparison.reflected_irradiance_by_bounce with seeds added (seed
    numbers continuing) until the first bounce's and the sum's relative standard
    errors are at most `target_relative_se`; RuntimeError past `max_seeds`."""
    result = mc.reflected_irradiance_by_bounce(mi_scene, sensor_index, bounces,
                                               samples=samples, seeds=seeds)
    while (worst := _worst_relative_se(result)) > target_relative_se:
        if result.seeds >= max_seeds:
            raise RuntimeError(
                f"receiver {sensor_index}: relative standard error {worst:.2%} after "
                f"{result.seeds} seeds of {result.samples} samples (target "
                f"{target_relative_se:.2%}); raise --max-seeds or --samples")
        # SE ~ 1/sqrt(seeds): the seeds that reach the target, with a 25 % margin for
        # the estimate's own noise, at least 8 more
        wanted = math.ceil(1.25 * result.seeds * (worst / target_relative_se) ** 2)
        extra = min(max(wanted - result.seeds, 8), max_seeds - result.seeds)
        result = _merge(result, mc.reflected_irradiance_by_bounce(
            mi_scene, sensor_index, bounces, samples=samples, seeds=extra,
            first_seed=result.seeds))
    return result


def regeneration_command(scene_file: str, receivers: str, out_file: str, *,
                         case: str, bounces: int, samples: int, seeds: int,
                         max_seeds: int, target_relative_se: float,
                         lambertian_order: float | None, power_w: float,
                         variant: str) -> str:
    """The scripts/compare_mitsuba.py command line that writes this reference."""
    args = ["python", "scripts/compare_mitsuba.py", scene_file, "--receivers", receivers]
    if lambertian_order is not None:
        args += ["--lambertian-order", f"{lambertian_order:g}", "--power-w", f"{power_w:g}"]
    args += ["--bounces", str(bounces), "--samples", str(samples), "--seeds", str(seeds),
             "--max-seeds", str(max_seeds), "--target-se", f"{target_relative_se:g}",
             "--variant", variant, "--case", case, "--save-reference", out_file]
    return shlex.join(args)


def render_reference(scene_path, receivers: str, out_file, *, case: str | None = None,
                     bounces: int = 3, samples: int = DEFAULT_SAMPLES,
                     seeds: int = DEFAULT_SEEDS, max_seeds: int = DEFAULT_MAX_SEEDS,
                     target_relative_se: float = TARGET_RELATIVE_SE,
                     lambertian_order: float | None = None, power_w: float = 1.0,
                     variant: str = mitsuba_scene.MITSUBA_VARIANT, echo=print) -> dict:
    """Render the reference of `receivers` (a preset name or a repository file) in the
    scene and return its JSON dict (see the module docstring); :func:`save_reference`
    writes it."""
    scene_file = repository_relative(scene_path)
    try:
        out_rel = repository_relative(out_file)
    except ValueError:  # a scratch file: the command names it as given
        out_rel = str(out_file)
    receivers_spec = receivers if receivers in mc.RECEIVER_PRESETS else (
        repository_relative(receivers))
    chosen = mc.load_receivers(receivers)
    case = case or Path(out_file).stem
    scene = load_scene(REPO_ROOT / scene_file)
    emitters_note = "as in the scene file"
    if lambertian_order is not None:
        scene = mc.with_lambertian_emitters(scene, lambertian_order, power_w)
        emitters_note = f"!Lambertian order {lambertian_order:g}, {power_w:g} W each"
    mi_scene = mitsuba_scene.load_mitsuba_scene(
        scene, [(r.position, r.normal) for r in chosen], variant=variant)
    rows, used_samples, t0 = [], 0, time.perf_counter()
    for i, r in enumerate(chosen):
        result = render_to_precision(mi_scene, i, bounces, samples=samples, seeds=seeds,
                                     max_seeds=max_seeds,
                                     target_relative_se=target_relative_se)
        total, total_se = result.total_w_m2()
        used_samples = result.samples
        rows.append({
            "name": r.name, "position_m": [float(x) for x in r.position],
            "normal": [float(x) for x in r.normal],
            "seeds": result.seeds,
            "direct_w_m2": mc.mitsuba_direct_irradiance(mi_scene, r.position, r.normal),
            "reflected_w_m2": {"mean": result.mean_w_m2.tolist(),
                               "standard_error": result.standard_error_w_m2.tolist()},
            "reflected_total_w_m2": {"mean": total, "standard_error": total_se},
            "wall_s": round(result.wall_s, 1)})
        m, se = result.mean_w_m2, result.standard_error_w_m2
        echo(f"  {r.name}: " + ", ".join(
            f"{m[k]:.4e} +- {100 * se[k] / abs(m[k]):.2f} %" if m[k] else "0"
            for k in range(bounces))
            + f"; 1-{bounces} {total:.4e} +- {100 * total_se / total:.2f} % "
              f"({result.seeds} seeds, {result.wall_s:.0f} s)")
    import mitsuba

    return {
        "format_version": REFERENCE_FORMAT_VERSION,
        "case": case, "scene_file": scene_file,
        "scene_content_hash": scene_content_hash(REPO_ROOT / scene_file),
        "emitters": {"note": emitters_note, "lambertian_order": lambertian_order,
                     "power_w": power_w if lambertian_order is not None else None},
        "bounces": bounces, "receivers_preset": receivers_spec,
        "target_relative_standard_error": target_relative_se,
        "mitsuba": {"version": mitsuba.__version__, "variant": variant,
                    "integrator": "path, hide_emitters, no Russian roulette; bounce k = "
                                  "max_depth k + 1 minus max_depth k",
                    "sampler": mitsuba_scene.RECEIVER_SAMPLER,
                    "samples_per_render": int(used_samples),
                    "seeds": "per receiver, numbered from 0",
                    "receiver_radius_m": mitsuba_scene.RECEIVER_RADIUS_M},
        "created": datetime.date.today().isoformat(),
        "wall_s": round(time.perf_counter() - t0, 1),
        "command": regeneration_command(
            scene_file, receivers_spec, out_rel, case=case, bounces=bounces,
            samples=samples, seeds=seeds, max_seeds=max_seeds,
            target_relative_se=target_relative_se, lambertian_order=lambertian_order,
            power_w=power_w, variant=variant),
        "receivers": rows}


def save_reference(reference: dict, out_file) -> None:
    Path(out_file).parent.mkdir(parents=True, exist_ok=True)
    Path(out_file).write_text(json.dumps(reference, indent=1) + "\n")


@dataclasses.dataclass(frozen=True)
class StoredReceiver:
    """One receiver of a stored reference."""

    name: str
    position_m: tuple  # (3,) m
    normal: tuple  # (3,)
    seeds: int
    mean_w_m2: np.ndarray  # (K,) W/m^2, bounce 1..K
    standard_error_w_m2: np.ndarray  # (K,) W/m^2
    total_w_m2: float  # W/m^2, bounce 1..K sum
    total_standard_error_w_m2: float  # W/m^2


@dataclasses.dataclass(frozen=True)
class StoredReference:
    """A stored reference file, as read by :func:`load_reference`."""

    path: Path
    case: str
    scene_file: str  # repository-relative
    scene_content_hash: str
    lambertian_order: float | None
    power_w: float | None
    bounces: int
    samples_per_render: int
    variant: str
    mitsuba_version: str
    command: str
    receivers: tuple  # StoredReceiver

    @property
    def scene_path(self) -> Path:
        return REPO_ROOT / self.scene_file


def load_reference(path) -> StoredReference:
    d = json.loads(Path(path).read_text())
    receivers = tuple(StoredReceiver(
        r["name"], tuple(r["position_m"]), tuple(r["normal"]), int(r["seeds"]),
        np.array(r["reflected_w_m2"]["mean"], float),
        np.array(r["reflected_w_m2"]["standard_error"], float),
        float(r["reflected_total_w_m2"]["mean"]),
        float(r["reflected_total_w_m2"]["standard_error"])) for r in d["receivers"])
    return StoredReference(
        Path(path), d["case"], d["scene_file"], d["scene_content_hash"],
        d["emitters"]["lambertian_order"], d["emitters"]["power_w"], int(d["bounces"]),
        int(d["mitsuba"]["samples_per_render"]), d["mitsuba"]["variant"],
        d["mitsuba"]["version"], d["command"], receivers)


def ours_at_reference(ref: StoredReference, cache_dir=None) -> dict:
    """{"reference": (K, N), "fast": (K, N)} W/m^2: our ReflectionModel (default
    settings) at the stored receivers, with the reference's emitters."""
    from aira_drake.light.emitters import emitters_from_scene
    from aira_drake.light.reflections.model import default_cache_dir
    from aira_drake.light.scene_reflections import scene_reflections
    from aira_drake.scene.geometry import SceneGeometry

    scene = load_scene(ref.scene_path)
    if ref.lambertian_order is not None:
        scene = mc.with_lambertian_emitters(scene, ref.lambertian_order, ref.power_w)
    model = scene_reflections(
        SceneGeometry.from_scene(scene), emitters_from_scene(scene), ref.bounces,
        cache_dir=cache_dir or default_cache_dir())
    p = np.array([r.position_m for r in ref.receivers], float)
    n = np.array([r.normal for r in ref.receivers], float)
    return {"reference": model.reflected_irradiance_reference(p, n),
            "fast": model.reflected_irradiance(p, n)}


def error_table(references, cache_dir=None) -> str:
    """Markdown: per case and receiver, our first bounce and bounce 1..K sum against
    Mitsuba's, for the reference gather and the fast path (relative errors)."""
    lines = ["| case / receiver | first bounce ref / fast | bounces 1-3 ref / fast |",
             "|---|---|---|"]
    for ref in references:
        ours = ours_at_reference(ref, cache_dir)
        for i, r in enumerate(ref.receivers):
            first = [ours[k][0, i] / r.mean_w_m2[0] - 1.0 for k in ("reference", "fast")]
            total = [ours[k][:, i].sum() / r.total_w_m2 - 1.0 for k in ("reference", "fast")]
            lines.append(f"| {ref.case} {r.name} | {100 * first[0]:+.1f} % / "
                         f"{100 * first[1]:+.1f} % | {100 * total[0]:+.1f} % / "
                         f"{100 * total[1]:+.1f} % |")
    return "\n".join(lines)
