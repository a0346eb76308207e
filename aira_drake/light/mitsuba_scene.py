"""A project scene in Mitsuba 3, the independent renderer our light transport is
checked against (aira_drake.evaluation.mitsuba_comparison measures in it).

Mitsuba (PyPI ``mitsuba``; CPU variants ``scalar_rgb`` and ``llvm_ad_rgb``, see
aira_drake.light.mitsuba_variants) is imported inside functions, so the core imports
without it. Everything is gray: the RGB channels carry the same broadband value, and
a receiver reads W/m^2. :func:`mitsuba_scene_dict` builds
- the room's six faces as ``rectangle`` shapes facing into the room with the floor,
  ceiling and wall reflectances (``diffuse`` is one-sided: light arriving from behind
  a face is absorbed, as behind our opaque surfaces);
- boxes as ``cube`` shapes (outward normals), scaled and yawed about z;
- mesh obstacles as Mitsuba meshes of the file (trimesh), posed by roll-pitch-yaw and
  scale, inside-out files turned outward;
- each emitter as a point source radiating the scene pattern's exact intensity, a
  Python emitter plugin (:func:`point_pattern_emitter`; why a plugin, the patterns and
  the pad glass: aira_drake.light.mitsuba_emitters).

The receiver (:func:`receiver_shape`): an ``irradiancemeter`` on a one-sided ``disk``
of radius RECEIVER_RADIUS_M facing the normal, an ideal cosine receiver. Its mean
irradiance differs from the point value by the field's curvature over the disk, a
relative O((a/L)^2) with L the distance to the nearest surface or source (>= 0.1 m for
the receivers we compare): < 1e-4 for a = 1 mm. Its BSDF is black, so it absorbs what
falls on it: 3e-4 sr seen from 0.1 m, negligible.

Frames: world W, z up, metres; irradiance W/m^2.
"""

from __future__ import annotations

import math

import numpy as np

from aira_drake.light import mitsuba_emitters_jit
from aira_drake.light.mitsuba_emitters import (  # noqa: F401  (the adapter's API)
    GlassPad, PointPatternSource, _emitter_class, lambertian_intensity_per_watt,
    pattern_intensity_per_watt, sources_from_scene, tabulated_intensity_per_watt)
from aira_drake.light.mitsuba_emitters import _frame
from aira_drake.light.mitsuba_variants import (  # noqa: F401  (the adapter's API)
    JIT_VARIANT, MITSUBA_VARIANT, SUPPORTED_VARIANTS, active_mitsuba, fastest_variant,
    import_mitsuba, llvm_variant_works, mitsuba_for, variant_of)
from aira_drake.scene import schema as scene_mod

# m, radius of the irradiance-meter disk (see the module docstring for the bias).
RECEIVER_RADIUS_M = 1e-3

# Sampler of the receiver renders: correlated multi-jittered sampling (Kensler 2013)
# draws its values as a function of (seed, sample index, dimension), so renders of
# different max_depth with one seed share their paths (see mitsuba_comparison), and a
# seed permutes the strata independently. It rounds the sample count up to m x n
# strata (5000 -> 5040). Measured on a point source above a plane, first bounce,
# 4096 samples x 8 seeds: standard error 0.001 % against 0.36 % with `independent`.
RECEIVER_SAMPLER = "multijitter"


def point_pattern_emitter(source: PointPatternSource, variant: str = MITSUBA_VARIANT):
    """A Mitsuba emitter object radiating `source` in `variant` (goes into a scene dict
    of that variant as is)."""
    mi = import_mitsuba(variant)
    cls = (mitsuba_emitters_jit.jit_emitter_class() if variant == JIT_VARIANT
           else _emitter_class())
    return cls(mi.Properties(), source)


# ----------------------------------------------------------------------------------
# Geometry.
# ----------------------------------------------------------------------------------


def _transform(columns, origin):
    """ScalarTransform4f with the given 3 column vectors and translation.

    The columns must be right-handed: Mitsuba's rectangle and disk take their normal
    from the cross product of the first two, not from the third."""
    mi = active_mitsuba()
    m = np.eye(4)
    m[:3, :3] = np.stack([np.asarray(c, float) for c in columns], axis=1)
    if np.linalg.det(m[:3, :3]) <= 0.0:
        raise ValueError(f"left-handed or degenerate frame {columns}")
    m[:3, 3] = np.asarray(origin, float)
    return mi.ScalarTransform4f(m.tolist())


def _diffuse(reflectance: float) -> dict:
    return {"type": "diffuse",
            "reflectance": {"type": "rgb", "value": [float(reflectance)] * 3}}


def _rectangle(center, half_u, half_v, normal, reflectance) -> dict:
    """Mitsuba's rectangle ([-1, 1]^2 in z = 0, normal +z) mapped onto a face; its
    normal is along half_u x half_v, which must be along `normal`."""
    return {"type": "rectangle", "to_world": _transform([half_u, half_v, normal], center),
            "bsdf": _diffuse(reflectance)}


def _rotation_rpy_deg(rpy_deg) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): extrinsic roll-pitch-yaw (Drake's convention)."""
    r, p, y = (math.radians(a) for a in rpy_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def room_shapes(room) -> dict:
    """The room's six inner faces, normals into the room."""
    lo, hi = np.asarray(room.min, float), np.asarray(room.max, float)
    c, h, e, rho = 0.5 * (lo + hi), 0.5 * (hi - lo), np.eye(3), room.reflectance
    shapes = {}
    for k, axis in enumerate("xyz"):
        i, j = (k + 1) % 3, (k + 2) % 3  # e_i x e_j = e_k
        for side, sign, u, v in (("min", 1.0, i, j), ("max", -1.0, j, i)):
            center = c.copy()
            center[k] = lo[k] if sign > 0 else hi[k]
            reflectance = rho.walls if k < 2 else (rho.floor if sign > 0 else rho.ceiling)
            shapes[f"room_{axis}{side}"] = _rectangle(center, h[u] * e[u], h[v] * e[v],
                                                      sign * e[k], reflectance)
    return shapes


def box_shape(box) -> dict:
    """Mitsuba's cube ([-1, 1]^3, outward normals) scaled, yawed and placed."""
    R = _rotation_rpy_deg([0.0, 0.0, box.yaw_deg])
    half = 0.5 * np.asarray(box.size, float)
    return {"type": "cube", "to_world": _transform([R[:, i] * half[i] for i in range(3)],
                                                   box.center),
            "bsdf": _diffuse(box.reflectance)}


def mesh_shape(obstacle):
    """A Mitsuba mesh of a MeshObstacle (file already resolved by load_scene)."""
    import trimesh

    mi = active_mitsuba()
    solid = trimesh.load(obstacle.file, force="mesh")
    T = np.eye(4)
    T[:3, :3] = _rotation_rpy_deg(obstacle.rpy_deg) * float(obstacle.scale)
    T[:3, 3] = obstacle.position
    solid.apply_transform(T)
    if solid.is_watertight and solid.volume < 0:
        solid.invert()  # inside-out file: normals towards free space, as our mesh does
    vertices = np.asarray(solid.vertices, np.float32)
    faces = np.asarray(solid.faces, np.uint32)
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(_diffuse(obstacle.reflectance))
    mesh = mi.Mesh(obstacle.name or "mesh", len(vertices), len(faces), props=props,
                   has_vertex_normals=False, has_vertex_texcoords=False)
    params = mi.traverse(mesh)
    params["vertex_positions"] = type(params["vertex_positions"])(vertices.ravel())
    params["faces"] = type(params["faces"])(faces.ravel())
    params.update()
    return mesh


def receiver_shape(p_W, n_W, *, radius_m: float = RECEIVER_RADIUS_M) -> dict:
    """A black one-sided disk at p_W facing n_W carrying a 1 x 1 irradiancemeter."""
    n = np.asarray(n_W, float)
    n /= np.linalg.norm(n)
    t1, t2 = _frame(n)
    return {"type": "disk", "to_world": _transform([radius_m * t1, radius_m * t2, n], p_W),
            "bsdf": _diffuse(0.0),
            "sensor": {"type": "irradiancemeter",
                       "sampler": {"type": RECEIVER_SAMPLER, "sample_count": 1},
                       "film": {"type": "hdrfilm", "width": 1, "height": 1,
                                "pixel_format": "rgb", "rfilter": {"type": "box"}}}}


def mitsuba_scene_dict(scene: scene_mod.Scene, receivers=(), *,
                       variant: str = MITSUBA_VARIANT) -> dict:
    """A Mitsuba scene dict of `scene` in `variant` (set by this call): room, boxes,
    meshes, emitters, and one irradiance-meter disk per (p_W, n_W) in `receivers`
    (sensor i is receiver i)."""
    import_mitsuba(variant)
    d = {"type": "scene"}
    if scene.room is not None:
        d.update(room_shapes(scene.room))
    for i, box in enumerate(scene.boxes):
        d[f"box_{i}"] = box_shape(box)
    for i, obstacle in enumerate(scene.meshes):
        d[f"mesh_{i}"] = mesh_shape(obstacle)
    for i, source in enumerate(sources_from_scene(scene)):
        d[f"emitter_{i}"] = point_pattern_emitter(source, variant)
    for i, (p, n) in enumerate(receivers):
        d[f"receiver_{i:04d}"] = receiver_shape(p, n)
    return d


def load_mitsuba_scene(scene: scene_mod.Scene, receivers=(), *,
                       variant: str = MITSUBA_VARIANT):
    """mi.Scene of mitsuba_scene_dict in `variant`; scene.sensors()[i] is
    receivers[i]."""
    d = mitsuba_scene_dict(scene, receivers, variant=variant)
    mi = import_mitsuba(variant)
    # optimize=False: the parser would merge the receivers' identical sensor dicts into
    # one sensor, which cannot sit on several disks.
    loaded = mi.load_dict(d, optimize=False)
    sensors = loaded.sensors()
    for i, (p, _) in enumerate(receivers):  # load_dict keeps the dict order; check it
        box = sensors[i].bbox()
        center = 0.5 * (np.asarray(box.min) + np.asarray(box.max))
        if np.linalg.norm(center - np.asarray(p, float)) > 2 * RECEIVER_RADIUS_M:
            raise RuntimeError(f"sensor {i} is not receiver {i}")
    return loaded
