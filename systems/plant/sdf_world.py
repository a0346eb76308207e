"""Gazebo (SDFormat) worlds as scenes, read through Drake's own SDFormat parser.

Robotics users already have their rooms as SDF worlds (PX4 and ArduPilot ship theirs
that way). ``import_sdf`` parses one into a MultibodyPlant, takes the geometry of its
static links (collision by default, or visual) and writes what a scene can hold:

- boxes upright in the world (rotated about z only) as `boxes:`; every other box,
  cylinder, sphere, capsule and ellipsoid as a triangle mesh written beside the scene;
  mesh files as `meshes:` (uniformly scaled in place, otherwise rewritten scaled);
- a ground plane (a half space facing up), or else a slab under everything, as the
  floor, moved to z = 0 as the scenes have it;
- a `room:` that only bounds the world (its geometry's extent plus a margin): its
  walls and ceiling are black, as open space is, and its floor has the floor's
  reflectance. A closed room's walls come from the world's own geometry.

What it cannot convert is reported, one line each, never dropped silently: links that
move (not static or welded), half spaces that are not a floor, and the elements that
are not geometry (lights, actors, plugins, populations). Gazebo's lights are not the
IR bulb: the landing station and its bulb are placed with ``station_xy``.
"""

import dataclasses
import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import trimesh
import yaml
from pydrake.geometry import (Box, Capsule, Convex, Cylinder, Ellipsoid, HalfSpace, Mesh,
                              Role, SceneGraph, Sphere)
from pydrake.math import RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex

from aira_drake.scene.loading import load_scene
from aira_drake.typed_yaml import SceneError

# m, the room's walls stand this far outside the world's geometry: no face of the
# room is coplanar with one of the world's (a ray would hit either).
ROOM_MARGIN_M = 0.5
# m, the room is at least this high (the shipped scenes' 3 m halls), and this much
# above the world's highest geometry.
MIN_ROOM_HEIGHT_M = 3.0
ROOM_HEADROOM_M = 0.5
# m, boxes standing on the floor reach this far into it, as the shipped scenes' walls
# do: a face coplanar with the floor would leave a ray to hit either.
FLOOR_SINK_M = 0.05
# Triangle counts of the tessellated shapes: 32 sides keep a cylinder's area within
# 0.5 % of the true one (a unit cylinder of unit length) and an icosphere of 3
# subdivisions (1280 faces) a sphere's within 0.5 %, well under the reflectances' own
# uncertainty.
CYLINDER_SECTIONS = 32
SPHERE_SUBDIVISIONS = 3
# SDF elements that hold no geometry, with what the user should do about them.
NOT_GEOMETRY = {
    "light": "Gazebo lights are not read: place the landing station and its IR bulb "
             "(import_sdf.py --station X Y)",
    "actor": "actors (animated people) are left out: the scene has no moving obstacles",
    "plugin": "plugins are left out",
    "population": "populations are left out: expand them into models",
}


@dataclasses.dataclass
class SdfImport:
    """A scene converted from an SDF file, ready to write."""

    scene: dict  # the scene file's mapping (aira_drake.scene.schema.Scene's keys)
    meshes: dict  # file name (relative to the scene) -> trimesh.Trimesh to write there
    notes: list  # one line per conversion or omission, for the user


def import_sdf(path: str | Path, *, geometry: str = "collision", reflectance: float = 0.5,
               model_reflectance: dict | None = None, floor_reflectance: float = 0.3,
               station_xy=None, mesh_dir: str = "meshes") -> SdfImport:
    """The scene of the SDF world or model at `path`.

    geometry: "collision" or "visual", which of each link's geometries to take.
    reflectance: diffuse reflectance (0..1) of every obstacle; model_reflectance
    overrides it per model name. floor_reflectance: the floor's. station_xy: [x, y] (m,
    in the SDF's frame) of the landing station with the IR bulb beneath it, or None.
    mesh_dir: folder, relative to the scene file, for the meshes this writes.
    """
    path = Path(path)
    if geometry not in ("collision", "visual"):
        raise ValueError(f"geometry must be collision or visual, got {geometry!r}")
    model_reflectance = dict(model_reflectance or {})
    for name, value in [("reflectance", reflectance), ("floor_reflectance", floor_reflectance),
                        *[(f"model_reflectance[{k}]", v) for k, v in model_reflectance.items()]]:
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"{name} must lie in [0, 1], got {value}")
    notes = _not_geometry_notes(path)
    plant, inspector = _parsed_plant(path)
    role = Role.kProximity if geometry == "collision" else Role.kIllustration
    context = plant.CreateDefaultContext()
    welded = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
    parts, floors = [], []
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        model = plant.GetModelInstanceName(body.model_instance())
        ids = inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), role)
        if not ids:
            continue
        if body.index() not in welded:
            notes.append(f"left out: link '{body.name()}' of model '{model}' moves (it is "
                         "not static): only static geometry becomes obstacles")
            continue
        X_WB = plant.EvalBodyPoseInWorld(context, body)
        for gid in ids:
            X_WG = X_WB @ inspector.GetPoseInFrame(gid)
            shape = inspector.GetShape(gid)
            label = f"{model}/{body.name()}/{inspector.GetName(gid).split('::')[-1]}"
            if isinstance(shape, HalfSpace):
                normal = X_WG.rotation().matrix()[:, 2]
                if normal[2] > 1.0 - 1e-9:
                    floors.append(float(X_WG.translation()[2]))
                    notes.append(f"{label}: ground plane -> the floor")
                else:
                    notes.append(f"left out: {label}, a half space that is not a floor "
                                 f"(normal {np.round(normal, 3).tolist()})")
                continue
            r = model_reflectance.get(model, reflectance)
            part = _part(label, shape, X_WG, r, path.parent, notes)
            if part is not None:
                parts.append(part)
    unknown = set(model_reflectance) - {p.label.split("/")[0] for p in parts}
    if unknown:
        raise ValueError("model_reflectance names models with no static geometry: "
                         + ", ".join(sorted(unknown)))
    if not parts:
        raise SceneError(path, "", f"no static {geometry} geometry to import")
    floor_z, parts = _floor(parts, floors, notes)
    return _scene(path, parts, floor_z, floor_reflectance, station_xy, mesh_dir, notes)


@dataclasses.dataclass
class _Part:
    """One obstacle: an upright box, or a mesh in world coordinates."""

    label: str
    reflectance: float
    box: tuple | None = None  # (centre (3,), size (3,), yaw deg)
    mesh: trimesh.Trimesh | None = None  # vertices in W
    mesh_file: tuple | None = None  # (path, position, rpy_deg, scale): a file used in place
    lo: np.ndarray = None  # (3,) m, world-frame bounds
    hi: np.ndarray = None


def _parsed_plant(path: Path):
    if not path.is_file():
        raise SceneError(path, "", "file not found")
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    try:
        Parser(plant).AddModels(str(path))
    except RuntimeError as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise SceneError(path, "", f"Drake's SDFormat parser cannot read it: {first}") from None
    plant.Finalize()
    return plant, scene_graph.model_inspector()


def _not_geometry_notes(path: Path) -> list:
    """One note per kind of element that holds no geometry, with how many there are."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return []  # Drake's parser reports the file's own problem
    notes = []
    for tag, what in NOT_GEOMETRY.items():
        count = sum(1 for _ in root.iter(tag))
        if count:
            notes.append(f"left out: {count} <{tag}> element(s); {what}")
    return notes


def _part(label, shape, X_WG, reflectance, sdf_dir: Path, notes) -> _Part | None:
    R = X_WG.rotation().matrix()
    p = np.asarray(X_WG.translation(), float)
    if isinstance(shape, Box):
        size = np.array([shape.width(), shape.depth(), shape.height()])
        if abs(R[2, 2] - 1.0) < 1e-9:  # upright: the scene's boxes turn about z only
            yaw = math.degrees(math.atan2(R[1, 0], R[0, 0]))
            half = 0.5 * (np.abs(R[:, :2]) @ size[:2])
            lo = p - np.array([half[0], half[1], size[2] / 2])
            hi = p + np.array([half[0], half[1], size[2] / 2])
            return _Part(label, reflectance, box=(p, size, yaw), lo=lo, hi=hi)
        local = trimesh.creation.box(extents=size)
    elif isinstance(shape, Cylinder):
        local = trimesh.creation.cylinder(radius=shape.radius(), height=shape.length(),
                                          sections=CYLINDER_SECTIONS)
    elif isinstance(shape, Sphere):
        local = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS,
                                           radius=shape.radius())
    elif isinstance(shape, Capsule):
        local = trimesh.creation.capsule(height=shape.length(), radius=shape.radius(),
                                         count=[CYLINDER_SECTIONS, CYLINDER_SECTIONS // 2])
    elif isinstance(shape, Ellipsoid):
        local = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=1.0)
        local.apply_scale([shape.a(), shape.b(), shape.c()])
    elif isinstance(shape, (Mesh, Convex)):
        return _mesh_file_part(label, shape, X_WG, reflectance, sdf_dir, notes)
    else:
        notes.append(f"left out: {label}, a {type(shape).__name__} (no such obstacle)")
        return None
    mesh = local.copy()
    mesh.apply_transform(X_WG.GetAsMatrix4())
    return _Part(label, reflectance, mesh=mesh, lo=mesh.bounds[0], hi=mesh.bounds[1])


def _mesh_file_part(label, shape, X_WG, reflectance, sdf_dir, notes) -> _Part | None:
    file = Path(shape.source().path() if hasattr(shape, "source") else shape.filename())
    if not file.is_absolute():
        file = sdf_dir / file
    try:
        local = trimesh.load(file, force="mesh")
    except Exception as e:  # trimesh raises many types for files it cannot read
        notes.append(f"left out: {label}, mesh {file} cannot be read ({type(e).__name__})")
        return None
    scale = np.asarray(shape.scale3(), float)
    mesh = local.copy()
    mesh.apply_scale(scale)
    mesh.apply_transform(X_WG.GetAsMatrix4())
    rpy = np.degrees(RollPitchYaw(X_WG.rotation()).vector())
    in_place = None
    if np.allclose(scale, scale[0]) and isinstance(shape, Mesh):
        in_place = (file, np.asarray(X_WG.translation(), float), rpy, float(scale[0]))
    return _Part(label, reflectance, mesh=None if in_place else mesh, mesh_file=in_place,
                 lo=mesh.bounds[0], hi=mesh.bounds[1])


def _floor(parts, floors, notes):
    """(floor height in the SDF's frame, the parts that stand on it)."""
    covers, lowest = False, None
    if floors:
        floor_z = max(floors)
    else:
        # No ground plane: a slab that lies under everything and spans the footprint of
        # everything else is the floor, and its top face is the floor's height.
        lowest = min(parts, key=lambda q: q.lo[2])
        others = [q for q in parts if q is not lowest]
        covers = bool(others) and lowest.box is not None and all(
            np.all(q.lo[:2] >= lowest.lo[:2] - 1e-6) and np.all(q.hi[:2] <= lowest.hi[:2] + 1e-6)
            for q in others) and all(q.lo[2] >= lowest.hi[2] - 1e-6 for q in others)
        if covers:
            floor_z = float(lowest.hi[2])
            notes.append(f"{lowest.label}: the slab under everything -> the floor")
        else:
            floor_z = float(lowest.lo[2])
            notes.append(f"no ground plane: the floor is laid at the lowest geometry, "
                         f"z = {floor_z:g} m")
    kept = []
    for q in parts:
        if q.hi[2] > floor_z + 1e-6:
            kept.append(q)
        elif not (not floors and covers and q is lowest):
            notes.append(f"left out: {q.label}, below the floor")
    return floor_z, kept


def _scene(path, parts, floor_z, floor_reflectance, station_xy, mesh_dir, notes):
    shift = np.array([0.0, 0.0, -floor_z])
    lo = np.min([q.lo for q in parts], axis=0) + shift
    hi = np.max([q.hi for q in parts], axis=0) + shift
    room_min = [float(lo[0] - ROOM_MARGIN_M), float(lo[1] - ROOM_MARGIN_M), 0.0]
    room_max = [float(hi[0] + ROOM_MARGIN_M), float(hi[1] + ROOM_MARGIN_M),
                float(max(MIN_ROOM_HEIGHT_M, hi[2] + ROOM_HEADROOM_M))]
    boxes, meshes, files = [], [], {}
    sunk = 0
    for q in parts:
        if q.box is not None:
            centre, size, yaw = q.box
            if abs(q.lo[2] - floor_z) < 1e-6:  # standing on the floor: sink it
                centre = centre - [0.0, 0.0, FLOOR_SINK_M / 2]
                size = size + [0.0, 0.0, FLOOR_SINK_M]
                sunk += 1
            boxes.append({"name": q.label, "center": _list(centre + shift),
                          "size": _list(size), "yaw_deg": round(float(yaw), 9),
                          "reflectance": q.reflectance})
        elif q.mesh_file is not None:
            file, position, rpy, scale = q.mesh_file
            meshes.append({"name": q.label, "file": str(file), "position": _list(position + shift),
                           "rpy_deg": _list(rpy), "scale": scale,
                           "reflectance": q.reflectance})
        else:
            name = f"{mesh_dir}/{len(files):03d}_{_file_stem(q.label)}.obj"
            mesh = q.mesh.copy()
            mesh.apply_translation(shift)
            files[name] = mesh
            meshes.append({"name": q.label, "file": name, "reflectance": q.reflectance})
    if sunk:
        notes.append(f"{sunk} box(es) standing on the floor run {FLOOR_SINK_M:g} m into it, "
                     "as the shipped scenes' walls do (no face coplanar with the floor)")
    scene = {
        "description": (f"Imported from {path.name} by scripts/import_sdf.py: its static "
                        "geometry, the floor moved to z = 0. The room only bounds the "
                        "world: black walls and ceiling, as open space."),
        "room": {"min": room_min, "max": room_max,
                 "reflectance": {"floor": floor_reflectance, "walls": 0.0, "ceiling": 0.0}},
        "boxes": boxes, "meshes": meshes,
    }
    if station_xy is not None:
        x, y = (float(v) for v in station_xy)
        # As the shipped scenes: the glass top 10 cm up, the bulb 5 cm beneath it.
        scene["station"] = {"position": [x, y, 0.10]}
        scene["emitters"] = [{"name": "ir_bulb", "position": [x, y, 0.05]}]
    else:
        notes.append("no landing station: give --station X Y to place it and its bulb")
    notes.append(f"floor: z = {floor_z:g} m in the SDF is z = 0 in the scene")
    return SdfImport(scene, files, notes)


def _list(values) -> list:
    return [round(float(v), 9) for v in values]


def _file_stem(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in label)[:60]


def write_scene(imported: SdfImport, out: str | Path) -> Path:
    """Writes the scene to `out` and its meshes beside it (mesh files the world uses in
    place are referred to relative to the scene), then loads it with the scene's own
    checks (a station inside a wall, say). On a failed check, or if `out` or a mesh
    file exists already, nothing of it is left behind and nothing existing is
    touched."""
    out = Path(out)
    targets = [out] + [out.parent / name for name in imported.meshes]
    for target in targets:
        if target.exists():
            raise FileExistsError(f"{target} exists: give a new file name (nothing was "
                                  "written)")
    scene = dict(imported.scene)
    scene["meshes"] = [dict(m) for m in scene["meshes"]]
    for m in scene["meshes"]:
        if Path(m["file"]).is_absolute():
            m["file"] = os.path.relpath(m["file"], out.parent.resolve())
    header = "".join(f"# {line}\n" for line in imported.notes)
    text = ("# Imported by scripts/import_sdf.py; what it did and left out:\n" + header
            + yaml.safe_dump(scene, sort_keys=False, width=88, default_flow_style=None))
    out.parent.mkdir(parents=True, exist_ok=True)
    written = []
    try:
        for name, mesh in imported.meshes.items():
            (out.parent / name).parent.mkdir(parents=True, exist_ok=True)
            mesh.export(out.parent / name)
            written.append(out.parent / name)
        out.write_text(text)
        written.append(out)
        load_scene(out)
    except BaseException:
        for f in written:
            f.unlink(missing_ok=True)
        raise
    return out
