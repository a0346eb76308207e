"""Our diffuse reflections against Mitsuba 3, receiver by receiver and bounce by bounce.

The library half of ``scripts/compare_mitsuba.py``. For each receiver (a point and a
normal, an ideal cosine receiver):

- Mitsuba: the project scene built by aira_drake.light.mitsuba_scene, an
  ``irradiancemeter`` disk at the receiver, the ``path`` integrator with
  ``hide_emitters`` and Russian roulette off (:func:`reflected_irradiance_by_bounce`);
- ours: ReflectionModel (default settings, cached per scene) through its brute-force
  gather, ``reflected_irradiance_reference`` (what ``point_irradiance(...,
  method="reference")`` and ``scripts/irradiance.py --reference`` report), and its fast
  path, ``reflected_irradiance`` (what the flights' photodiodes receive, and
  irradiance.py's default);
- the direct light of both, as a check that the two scenes agree (sources, glass,
  occlusion).

Depth convention of Mitsuba's ``path`` (checked on closed forms in
tests/core/test_mitsuba_reference.py): max_depth = 1 keeps the emitters a sensor ray
hits; max_depth = 2 adds next-event estimation at the first surface a sensor ray hits,
i.e. light reflected once on its way to the receiver. Bounce k is therefore
render(max_depth = k + 1) - render(max_depth = k). The renders of one seed share their
random numbers (mitsuba_scene.RECEIVER_SAMPLER indexes them by sample and dimension), so
their paths agree up to depth k and the difference is the depth-(k + 1) term of the same
paths, far less noisy than the difference of two independent renders. The standard
error is the spread over independent seeds / sqrt(seeds).

Frames: world W, z up, metres; irradiance W/m^2.
"""

import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np

from aira_drake.light import mitsuba_scene
from aira_drake.light.emitters import emitters_from_scene
from aira_drake.light.light_field import point_irradiance
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.loading import load_scene
from aira_drake.scene.schema import Lambertian, Scene

# ----------------------------------------------------------------------------------
# Receivers.
# ----------------------------------------------------------------------------------


@dataclasses.dataclass
class Receiver:
    """An ideal cosine receiver (one entry of a receivers file)."""

    name: str = ""
    position: list[float] = dataclasses.field(default_factory=list)  # m, world frame
    normal: list[float] = dataclasses.field(default_factory=list)  # any non-zero length


@dataclasses.dataclass
class ReceiverList:
    """A receivers file: ``receivers: [{name, position: [x, y, z], normal: [...]}]``."""

    receivers: list[Receiver] = dataclasses.field(default_factory=list)


# The door scene (scenes/nlos_env4.yaml), far room B (x > 5.05): the beside_door start
# facing the dividing wall, points in the door's shadow (no direct light), near and
# facing walls, under the ceiling patch lit through the door, and front_of_door facing
# the door (it sees room A's lit ceiling only through the opening).
ENV4_FAR_ROOM = [
    Receiver("beside_door", [5.6, 1.0, 1.1], [-1.0, 0.0, 0.0]),
    Receiver("south_up", [7.5, 1.0, 1.1], [0.0, 0.0, 1.0]),
    Receiver("north_down", [7.5, 5.0, 1.1], [0.0, 0.0, -1.0]),
    Receiver("far_corner_up", [9.0, 5.3, 1.1], [0.0, 0.0, 1.0]),
    Receiver("facing_east_wall", [9.6, 3.0, 1.5], [1.0, 0.0, 0.0]),
    Receiver("facing_wall_north_of_door", [5.3, 4.6, 1.5], [-1.0, 0.0, 0.0]),
    Receiver("shadow_low", [6.0, 1.8, 0.3], [0.0, 0.0, 1.0]),
    Receiver("under_lit_ceiling", [5.8, 3.0, 2.5], [0.0, 0.0, 1.0]),
    Receiver("front_of_door_facing_door", [6.0, 3.0, 1.0], [-1.0, 0.0, 0.0]),
]
# The hall (scenes/los_hall.yaml): 1 m, 3 m and 10 m from the pad, 1.1 m high, facing
# down (the README's reflected-to-direct ratios).
HALL_DOWNWARD = [
    Receiver("hall_1m_down", [1.0, 0.0, 1.1], [0.0, 0.0, -1.0]),
    Receiver("hall_3m_down", [3.0, 0.0, 1.1], [0.0, 0.0, -1.0]),
    Receiver("hall_10m_down", [10.0, 0.0, 1.1], [0.0, 0.0, -1.0]),
]

# The obstacle cases of the stored Mitsuba references (tests/data/mitsuba/*.json,
# tests/core/test_light_vs_mitsuba.py): per scene a receiver in shadow (no direct line
# to the source), one 0.1-0.15 m from a surface it faces, one facing a wall from 1 m,
# one beside an edge where lit surfaces pass out of view, and an open control point;
# every one at least 0.1 m from every surface, and each sees some directly lit surface
# (a first bounce that is not a vanishing part of the total: a receiver facing an
# unlit wall from 0.12 m, e.g. room B's face of the door wall, gets 2 % of its
# reflected light in the first bounce and needs 400 seeds for a 0.3 % error).
# The door (scenes/nlos_env4.yaml; the source in room A, the dividing wall's room-B
# face at x = 5.05 m, the door y = 2.545 .. 3.455 m, z < 2.03 m).
DOOR_OBSTACLES = [
    Receiver("shadow_low_behind_wall", [6.0, 1.8, 0.3], [0.0, 0.0, 1.0]),
    # 0.12 m from the east wall, facing the patch the door lets the source light
    Receiver("near_east_wall", [9.88, 3.0, 1.2], [1.0, 0.0, 0.0]),
    Receiver("facing_east_wall_1m", [9.0, 3.0, 1.5], [1.0, 0.0, 0.0]),
    # 0.15 m past the wall, 0.145 m beside the jamb: room A seen through the door
    Receiver("beside_door_jamb", [5.2, 2.4, 1.0], [-1.0, 0.0, 0.0]),
    Receiver("front_of_door", [6.0, 3.0, 1.0], [-1.0, 0.0, 0.0]),  # sees the source
    Receiver("open_room_a_down", [1.5, 4.5, 1.1], [0.0, 0.0, -1.0]),
]
# The L corridor (scenes/nlos_env5.yaml; the source in leg 2 at (6.25, 4.5), the inner
# block x < 5.5 m, y > 1.5 m, its corner edge at (5.5, 1.5)).
CORRIDOR_OBSTACLES = [
    Receiver("shadow_leg1_facing_corner", [4.5, 0.75, 1.1], [1.0, 0.0, 0.0]),
    # 0.12 m from the south wall, 0.5 m short of the corner, in shadow
    Receiver("near_south_wall_by_corner", [5.0, 0.12, 1.1], [0.0, -1.0, 0.0]),
    Receiver("facing_block_wall_1m", [3.5, 0.5, 1.2], [0.0, 1.0, 0.0]),
    # 0.15 m off both faces of the corner, just in its shadow, looking up leg 2
    Receiver("beside_corner_edge", [5.35, 1.35, 1.1], [1.0, 1.0, 0.0]),
    Receiver("far_leg1_facing_corner", [1.0, 0.75, 1.1], [1.0, 0.0, 0.0]),
    Receiver("open_leg2_down", [6.25, 2.5, 1.5], [0.0, 0.0, -1.0]),
]
# The box on the floor (tests/scenes/box_on_floor.yaml; the source at (2.0, 2.5),
# the box x = 3.5 .. 4.5 m, y = 2.0 .. 3.0 m, top 1.0 m).
BOX_ON_FLOOR_OBSTACLES = [
    Receiver("shadow_behind_box", [4.8, 2.5, 0.3], [0.0, 0.0, 1.0]),
    Receiver("near_box_back_face", [4.62, 2.5, 0.5], [-1.0, 0.0, 0.0]),  # 0.12 m
    Receiver("near_north_wall", [3.0, 4.88, 1.2], [0.0, 1.0, 0.0]),  # 0.12 m
    Receiver("facing_east_wall_1m", [5.0, 1.0, 1.5], [1.0, 0.0, 0.0]),
    # 0.12 m behind and above the box's back top edge, in its shadow, facing it
    Receiver("beside_box_top_edge", [4.62, 2.5, 1.12], [-1.0, 0.0, 0.0]),
    Receiver("open_down", [1.0, 1.5, 1.2], [0.0, 0.0, -1.0]),
]
# The mesh obstacle (tests/scenes/mesh_obstacle.yaml; the source at (2.0, 2.5),
# the ball of radius 0.6 m centred at (3.5, 2.5, 1.0)).
MESH_OBSTACLES = [
    # 0.9 m from the ball's centre on the line from the source through it
    Receiver("shadow_behind_ball", [4.26, 2.5, 1.48], [0.0, 0.0, 1.0]),
    Receiver("under_ball_facing_it", [3.5, 2.5, 0.28], [0.0, 0.0, 1.0]),  # 0.12 m
    # 0.15 m above the ball's top, in its shadow: the lit floor around its silhouette
    Receiver("above_ball_down", [3.5, 2.5, 1.75], [0.0, 0.0, -1.0]),
    # 0.15 m beside it, facing its lit-and-unlit side
    Receiver("beside_ball_side", [3.5, 3.25, 1.0], [0.0, -1.0, 0.0]),
    Receiver("facing_north_wall_1m", [3.5, 4.0, 1.0], [0.0, 1.0, 0.0]),
    Receiver("open_down", [1.0, 1.0, 1.2], [0.0, 0.0, -1.0]),
]
RECEIVER_PRESETS = {"env4_far_room": ENV4_FAR_ROOM, "hall_downward": HALL_DOWNWARD,
                    "door_obstacles": DOOR_OBSTACLES,
                    "corridor_obstacles": CORRIDOR_OBSTACLES,
                    "box_on_floor_obstacles": BOX_ON_FLOOR_OBSTACLES,
                    "mesh_obstacles": MESH_OBSTACLES}


def load_receivers(spec: str) -> list[Receiver]:
    """A preset name (RECEIVER_PRESETS) or a receivers YAML file (ReceiverList)."""
    if spec in RECEIVER_PRESETS:
        return list(RECEIVER_PRESETS[spec])
    path = Path(spec)
    if not path.is_file():
        raise ValueError(f"receivers '{spec}': neither a preset ("
                         + ", ".join(RECEIVER_PRESETS) + ") nor a file")
    from pydrake.common.yaml import yaml_load_typed

    try:
        receivers = yaml_load_typed(schema=ReceiverList, filename=str(path)).receivers
    except RuntimeError as e:  # Drake's message names the key
        raise ValueError(f"{path}: {e}") from None
    for i, r in enumerate(receivers):
        if len(r.position) != 3 or len(r.normal) != 3 or not np.any(r.normal):
            raise ValueError(f"{path}: receivers[{i}] needs a position [x, y, z] and a "
                             "non-zero normal [nx, ny, nz]")
        r.name = r.name or f"receiver_{i}"
    if not receivers:
        raise ValueError(f"{path}: no receivers")
    return receivers


def with_lambertian_emitters(scene: Scene, order: float, power_w: float) -> Scene:
    """A copy of `scene` whose emitters radiate a Lambertian of `order` and `power_w`
    watts each, from the same positions and axes."""
    emitters = [dataclasses.replace(e, pattern=Lambertian(order=float(order)),
                                    radiant_power_w=float(power_w))
                for e in scene.emitters]
    return dataclasses.replace(scene, emitters=emitters)


# ----------------------------------------------------------------------------------
# Mitsuba's side.
# ----------------------------------------------------------------------------------


def path_integrator(max_depth: int, variant: str = mitsuba_scene.MITSUBA_VARIANT):
    """Mitsuba's path tracer to max_depth, emitters hidden, Russian roulette off."""
    mi = mitsuba_scene.import_mitsuba(variant)
    return mi.load_dict({"type": "path", "max_depth": int(max_depth),
                         "rr_depth": int(max_depth) + 1, "hide_emitters": True})


@dataclasses.dataclass
class BounceIrradiance:
    """Mitsuba's reflected irradiance at one receiver, per bounce order 1..K."""

    per_seed_w_m2: np.ndarray  # (seeds, K) W/m^2, one estimate per seed and order
    samples: int  # samples per seed and render (after the sampler's rounding)
    wall_s: float  # s, all renders of this receiver
    variant: str = mitsuba_scene.MITSUBA_VARIANT  # the Mitsuba variant that rendered

    @property
    def seeds(self) -> int:
        return len(self.per_seed_w_m2)

    @property
    def mean_w_m2(self) -> np.ndarray:
        """(K,) W/m^2, mean over the seeds."""
        return self.per_seed_w_m2.mean(axis=0)

    @property
    def standard_error_w_m2(self) -> np.ndarray:
        """(K,) W/m^2, standard deviation over the seeds / sqrt(seeds)."""
        return self.per_seed_w_m2.std(axis=0, ddof=1) / math.sqrt(self.seeds)

    def total_w_m2(self) -> tuple[float, float]:
        """(mean, standard error) W/m^2 of the sum over the orders, from the per-seed
        sums (the orders of one seed are correlated)."""
        sums = self.per_seed_w_m2.sum(axis=1)
        return float(sums.mean()), float(sums.std(ddof=1) / math.sqrt(len(sums)))


def reflected_irradiance_by_bounce(mi_scene, sensor_index: int, bounces: int, *,
                                   samples: int, seeds: int, first_seed: int = 0
                                   ) -> BounceIrradiance:
    """Reflected irradiance at sensor `sensor_index` of `mi_scene`, orders 1..bounces.

    Per seed, renders max_depth 2 .. bounces + 1 with that seed (max_depth 1 would hold
    only the emitters the receiver sees, which are hidden: 0); bounce k is the
    difference of max_depth k + 1 and k. Renders in the variant `mi_scene` was built
    in.
    """
    if seeds < 2:
        raise ValueError("need at least 2 seeds for a standard error")
    variant = mitsuba_scene.variant_of(mi_scene)
    mi = mitsuba_scene.import_mitsuba(variant)
    integrators = [path_integrator(d, variant) for d in range(2, bounces + 2)]
    sensor = mi_scene.sensors()[sensor_index]
    per_seed = np.zeros((seeds, bounces))
    t0 = time.perf_counter()
    for s in range(seeds):
        cumulative = [0.0] + [
            float(np.asarray(mi.render(mi_scene, sensor=sensor, integrator=integrator,
                                       spp=int(samples), seed=first_seed + s)).ravel()[0])
            for integrator in integrators]
        per_seed[s] = np.diff(cumulative)
    used = int(sensor.sampler().sample_count())  # after the sampler's rounding
    return BounceIrradiance(per_seed, used, time.perf_counter() - t0, variant)


def mitsuba_direct_irradiance(mi_scene, p_W, n_W) -> float:
    """W/m^2 of direct light on a cosine receiver at p_W facing n_W, from each emitter's
    sample_direction and Mitsuba's shadow-ray test (exact for point sources), in the
    variant `mi_scene` was built in (a JIT variant's arrays hold one lane here)."""
    mi = mitsuba_scene.mitsuba_for(mi_scene)
    n = np.asarray(n_W, float) / np.linalg.norm(n_W)
    it = dr_zeros_interaction(mi)
    it.p = mi.Point3f(*(float(x) for x in p_W))
    it.n = mi.Normal3f(*(float(x) for x in n))  # spawn_ray_to starts the shadow ray
    # off the meter disk
    it.time = 0.0
    total = 0.0
    for emitter in mi_scene.emitters():
        ds, value = emitter.sample_direction(it, mi.Point2f(0.5, 0.5))
        cos_psi = float(np.asarray(ds.d, float).ravel() @ n)
        value_w_m2 = float(np.asarray(value, float).ravel()[0])
        blocked = bool(np.asarray(mi_scene.ray_test(it.spawn_ray_to(ds.p))).ravel()[0])
        if cos_psi > 0.0 and value_w_m2 > 0.0 and not blocked:
            total += value_w_m2 * cos_psi
    return total


def dr_zeros_interaction(mi):
    """An Interaction3f of one lane, zeroed (a JIT variant's default one is empty)."""
    if mi.variant() == mitsuba_scene.MITSUBA_VARIANT:
        return mi.Interaction3f()
    import drjit as dr

    return dr.zeros(mi.Interaction3f, 1)


# ----------------------------------------------------------------------------------
# The comparison.
# ----------------------------------------------------------------------------------


@dataclasses.dataclass
class ReceiverComparison:
    """One receiver: Mitsuba's and our irradiance (W/m^2)."""

    receiver: Receiver
    direct_ours: float  # W/m^2, aira_drake.light.light_field.point_irradiance
    direct_mitsuba: float  # W/m^2
    mitsuba: BounceIrradiance  # reflected, per order
    reference: np.ndarray  # (K,) W/m^2, reflected_irradiance_reference
    fast: np.ndarray  # (K,) W/m^2, reflected_irradiance

    def relative_error(self, ours: np.ndarray) -> np.ndarray:
        """(K,) (ours - Mitsuba) / Mitsuba per order."""
        return ours / self.mitsuba.mean_w_m2 - 1.0

    def relative_error_total(self, ours: np.ndarray) -> float:
        """Of the sum of the orders."""
        return float(ours.sum() / self.mitsuba.total_w_m2()[0] - 1.0)


@dataclasses.dataclass
class Comparison:
    scene_path: str
    emitters: str  # "as in the scene file" or the replacement
    bounces: int
    rows: list[ReceiverComparison]
    precompute_s: float  # s, ReflectionModel.build (0 when read from the cache)
    mitsuba_wall_s: float  # s, all Mitsuba renders
    variant: str = mitsuba_scene.MITSUBA_VARIANT  # the Mitsuba variant that rendered


def compare_with_mitsuba(scene_path, receivers: list[Receiver], *, bounces: int = 3,
                         samples: int, seeds: int, lambertian_order: float | None = None,
                         power_w: float = 1.0, cache_dir=None, progress=None,
                         variant: str = mitsuba_scene.MITSUBA_VARIANT) -> Comparison:
    """Mitsuba, our reference gather and our fast path at every receiver.

    Args:
        variant: the Mitsuba variant (mitsuba_scene.SUPPORTED_VARIANTS).
        lambertian_order: replace every emitter's pattern by a Lambertian of this order
            and `power_w` W (None: the scene's own emitters).
        cache_dir: the ReflectionModel cache (default its default_cache_dir()).
        progress: called with each finished ReceiverComparison (e.g. to print it).
    """
    from aira_drake.light.reflections.model import ReflectionModel, default_cache_dir

    scene = load_scene(scene_path)
    emitters_note = "as in the scene file"
    if lambertian_order is not None:
        scene = with_lambertian_emitters(scene, lambertian_order, power_w)
        emitters_note = f"!Lambertian order {lambertian_order:g}, {power_w:g} W each"
    geometry = SceneGeometry.from_scene(scene)
    t0 = time.perf_counter()
    model = ReflectionModel.build(geometry, emitters_from_scene(scene),
                                  cache_dir=cache_dir or default_cache_dir())
    precompute_s = 0.0 if model.from_cache else time.perf_counter() - t0
    if bounces > model.bounces:
        raise ValueError(f"the default ReflectionModel has {model.bounces} bounces; "
                         f"asked for {bounces}")
    p = np.array([r.position for r in receivers], float)
    n = np.array([r.normal for r in receivers], float)
    reference = model.reflected_irradiance_reference(p, n)[:bounces]
    fast = model.reflected_irradiance(p, n)[:bounces]
    mi_scene = mitsuba_scene.load_mitsuba_scene(scene, list(zip(p, n)), variant=variant)
    rows = []
    for i, r in enumerate(receivers):
        direct_ours = point_irradiance(scene, p[i], n[i], bounces=0)["direct_w_m2"]
        row = ReceiverComparison(
            r, direct_ours, mitsuba_direct_irradiance(mi_scene, p[i], n[i]),
            reflected_irradiance_by_bounce(mi_scene, i, bounces, samples=samples,
                                           seeds=seeds),
            reference[:, i], fast[:, i])
        rows.append(row)
        if progress is not None:
            progress(row)
    return Comparison(str(scene_path), emitters_note, bounces, rows, precompute_s,
                      sum(row.mitsuba.wall_s for row in rows), variant)


def _percent(x: float) -> str:
    return f"{100.0 * x:+7.1f} %" if math.isfinite(x) else "     n/a"


def format_receiver(row: ReceiverComparison) -> str:
    """The table block of one receiver."""
    r = row.receiver
    m, se = row.mitsuba.mean_w_m2, row.mitsuba.standard_error_w_m2
    lines = [f"{r.name}  p = {r.position} m, n = {r.normal}; direct: ours "
             f"{row.direct_ours:.4e}, Mitsuba {row.direct_mitsuba:.4e} W/m^2",
             "  order   Mitsuba (W/m^2)    SE     reference   error      fast path  error"]
    err_ref, err_fast = row.relative_error(row.reference), row.relative_error(row.fast)
    for k in range(len(m)):
        lines.append(f"  {k + 1:>5}   {m[k]:.4e}  {100 * se[k] / abs(m[k]):5.2f} %  "
                     f"{row.reference[k]:.4e} {_percent(err_ref[k])}  "
                     f"{row.fast[k]:.4e} {_percent(err_fast[k])}")
    total, total_se = row.mitsuba.total_w_m2()
    lines.append(f"  1-{len(m):<3}   {total:.4e}  {100 * total_se / abs(total):5.2f} %  "
                 f"{row.reference.sum():.4e} {_percent(row.relative_error_total(row.reference))}"
                 f"  {row.fast.sum():.4e} {_percent(row.relative_error_total(row.fast))}")
    return "\n".join(lines)


def format_table(comparison: Comparison) -> str:
    """The whole comparison as text."""
    first = comparison.rows[0].mitsuba if comparison.rows else None
    head = (f"{comparison.scene_path} (emitters {comparison.emitters}); Mitsuba "
            f"{comparison.variant}, {first.samples if first else 0} samples x "
            f"{first.seeds if first else 0} seeds per render, "
            f"{comparison.mitsuba_wall_s:.0f} s; errors are (ours - Mitsuba) / Mitsuba")
    return "\n\n".join([head] + [format_receiver(row) for row in comparison.rows])


def comparison_json(comparison: Comparison) -> dict:
    """A JSON-ready dict of the comparison."""
    import mitsuba

    rows = []
    for row in comparison.rows:
        m, se = row.mitsuba.mean_w_m2, row.mitsuba.standard_error_w_m2
        total, total_se = row.mitsuba.total_w_m2()
        rows.append({
            "name": row.receiver.name, "position_m": list(row.receiver.position),
            "normal": list(row.receiver.normal),
            "direct_w_m2": {"ours": row.direct_ours, "mitsuba": row.direct_mitsuba},
            "reflected_w_m2": {
                "mitsuba": m.tolist(), "mitsuba_standard_error": se.tolist(),
                "reference": row.reference.tolist(), "fast": row.fast.tolist(),
                "reference_relative_error": row.relative_error(row.reference).tolist(),
                "fast_relative_error": row.relative_error(row.fast).tolist()},
            "reflected_total_w_m2": {
                "mitsuba": total, "mitsuba_standard_error": total_se,
                "reference": float(row.reference.sum()), "fast": float(row.fast.sum()),
                "reference_relative_error": row.relative_error_total(row.reference),
                "fast_relative_error": row.relative_error_total(row.fast)},
            "mitsuba_wall_s": row.mitsuba.wall_s})
    first = comparison.rows[0].mitsuba if comparison.rows else None
    return {"scene": comparison.scene_path, "emitters": comparison.emitters,
            "bounces": comparison.bounces,
            "mitsuba": {"version": mitsuba.__version__, "variant": comparison.variant,
                        "integrator": "path, hide_emitters, no Russian roulette",
                        "sampler": mitsuba_scene.RECEIVER_SAMPLER,
                        "samples_per_render": first.samples if first else 0,
                        "seeds": first.seeds if first else 0,
                        "receiver_radius_m": mitsuba_scene.RECEIVER_RADIUS_M,
                        "wall_s": comparison.mitsuba_wall_s},
            "ours": {"reflection_model": "default settings",
                     "precompute_s": comparison.precompute_s},
            "receivers": rows}


def run(scene_path, *, receivers: str, bounces: int, samples: int, seeds: int,
        json_out=None, lambertian_order: float | None = None, power_w: float = 1.0,
        variant: str = mitsuba_scene.MITSUBA_VARIANT, echo=print) -> Comparison:
    """What scripts/compare_mitsuba.py does: compare, print the table (receiver by
    receiver as they finish), write the JSON."""
    chosen = load_receivers(receivers)
    echo(f"{scene_path}: {len(chosen)} receivers, {bounces} bounces, Mitsuba {variant} "
         f"{samples} samples x {seeds} seeds per render")
    comparison = compare_with_mitsuba(
        scene_path, chosen, bounces=bounces, samples=samples, seeds=seeds,
        lambertian_order=lambertian_order, power_w=power_w, variant=variant,
        progress=lambda row: echo(format_receiver(row) + "\n"))
    echo(f"Mitsuba: {comparison.mitsuba_wall_s:.1f} s in all; our precomputation "
         f"{comparison.precompute_s:.1f} s (0: cached)")
    if json_out is not None:
        Path(json_out).write_text(json.dumps(comparison_json(comparison), indent=1) + "\n")
        echo(f"wrote {json_out}")
    return comparison
