"""Scene files: the typed schema, loading, and validation with clear errors.

A scene is a YAML file read with ``pydrake.common.yaml.yaml_load_typed`` into the
dataclasses below. Lengths are metres, angles degrees in files (radians inside the
library), powers watts. Every field carries a comment; the public keys are documented
in README.md ("Scene files").

Bad input ends in one :class:`SceneError` naming the file, the key path and what was
expected. We walk the raw YAML tree against the schema before handing it to
``yaml_load_typed`` because Drake's loader reports neither the file nor the key path
(and would, for instance, iterate a string where a list was expected).
"""



import dataclasses
import hashlib
import math
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed


class SceneError(ValueError):
    """A scene file that cannot be used; the message names file, key path and fix."""

    def __init__(self, file: str | Path, key_path: str, problem: str):
        self.file = str(file)
        self.key_path = key_path
        self.problem = problem
        super().__init__(f"{self.file}: {key_path or '<top level>'}: {problem}")


def _vec(*values: float):
    return dataclasses.field(default_factory=lambda: list(values))


# ----------------------------------------------------------------------------------
# Schema.
# ----------------------------------------------------------------------------------


@dataclasses.dataclass
class RoomReflectance:
    """Diffuse (Lambertian) reflectances of the room's inner faces, in [0, 1]."""

    floor: float = 0.3  # grey carpet / concrete, typical indoor value
    ceiling: float = 0.8  # white painted ceiling
    walls: float = 0.6  # light painted walls


@dataclasses.dataclass
class Room:
    """An axis-aligned enclosure; its six inner faces reflect and collide."""

    min: list[float] = _vec(-5.0, -5.0, 0.0)  # m, world frame corner
    max: list[float] = _vec(5.0, 5.0, 3.0)  # m, opposite corner
    reflectance: RoomReflectance = dataclasses.field(default_factory=RoomReflectance)


@dataclasses.dataclass
class Box:
    """A solid box obstacle (furniture, wall segment)."""

    center: list[float] = _vec(0.0, 0.0, 0.5)  # m, world frame
    size: list[float] = _vec(1.0, 1.0, 1.0)  # m, full extents along the box axes
    yaw_deg: float = 0.0  # deg, rotation about world z
    reflectance: float = 0.5  # diffuse reflectance of all its faces
    name: str = ""  # optional label for logs and Meshcat


@dataclasses.dataclass
class MeshObstacle:
    """A triangle mesh obstacle in any format trimesh loads."""

    file: str = ""  # path relative to the scene file
    position: list[float] = _vec(0.0, 0.0, 0.0)  # m, world frame
    rpy_deg: list[float] = _vec(0.0, 0.0, 0.0)  # deg, roll-pitch-yaw (extrinsic x-y-z)
    scale: float = 1.0  # uniform scale applied before the pose
    reflectance: float = 0.5  # diffuse reflectance of all its faces
    name: str = ""


@dataclasses.dataclass
class Lambertian:
    """Generalised Lambertian I = (m+1)/(2 pi) P cos^m(theta); give one of the two."""

    order: float | None = None  # m >= 0 (m = 1: ideal Lambertian)
    half_power_angle_deg: float | None = None  # m = -ln 2 / ln cos(phi_half)


@dataclasses.dataclass
class Tabulated:
    """Axially symmetric table of relative intensity against the angle off the axis."""

    angles_deg: list[float] = dataclasses.field(default_factory=list)  # 0 .. 180
    relative_intensity: list[float] = dataclasses.field(default_factory=list)  # >= 0


@dataclasses.dataclass
class PaperSource:
    """One of the four light fields the AIRA paper measured (see emitters.py)."""

    name: str = "ir_bulb"  # ir_bulb | vcsel_no_lens | vcsel_lens1 | vcsel_lens2


PAPER_SOURCE_NAMES = ("ir_bulb", "vcsel_no_lens", "vcsel_lens1", "vcsel_lens2")

Pattern = typing.Union[PaperSource, Lambertian, Tabulated]


@dataclasses.dataclass
class IrBulbSpectrum:
    """The IR LED bulb's spectrum (aira_drake.light.spectra: 845 nm peak, 40 nm FWHM)."""


@dataclasses.dataclass
class Blackbody:
    """A thermal source: Planck's law at the given temperature (incandescent lamp)."""

    temperature_k: float = 2800.0  # K, filament temperature (> 0)


@dataclasses.dataclass
class EmissionLine:
    """A Gaussian emission line (an LED or VCSEL of another wavelength)."""

    peak_nm: float = 850.0  # nm, peak wavelength, inside 300..1200 nm
    fwhm_nm: float = 40.0  # nm, full width at half maximum (> 0)


Spectrum = typing.Union[IrBulbSpectrum, Blackbody, EmissionLine]


@dataclasses.dataclass
class Emitter:
    """A point light source with an axially symmetric radiant intensity pattern."""

    name: str = "bulb"
    position: list[float] = _vec(0.0, 0.0, 0.05)  # m, world frame
    direction: list[float] = _vec(0.0, 0.0, 1.0)  # pattern axis, any non-zero length
    # W, optical (radiant) power. The default is the IR bulb calibration rounded,
    # emitters.IR_BULB_RADIANT_POWER_W = 1.0899 W (direct signal of 1 ADC LSB on a
    # side-facing OPT101 behind the default filters at 40 m, 1.2 m high); see there
    # for how it was derived.
    radiant_power_w: float = 1.09
    pattern: Pattern = dataclasses.field(default_factory=PaperSource)
    # What it emits per nm (aira_drake.light.spectra); radiant_power_w is the total over all
    # wavelengths. The photodiodes weight it through the scenario's filters.
    spectrum: Spectrum = dataclasses.field(default_factory=IrBulbSpectrum)


@dataclasses.dataclass
class Station:
    """The landing pad: a glass sheet with the IR bulb centred beneath it."""

    position: list[float] = _vec(0.0, 0.0, 0.10)  # m, centre of the glass top face
    pad_size: list[float] = _vec(0.20, 0.25)  # m, glass sheet x and y (paper: 20 x 25 cm)
    # Anti-reflective glass: ~0.5 % reflection per coated face plus ~1 % bulk absorption
    # at 850 nm, so ~0.98 (the paper shows "minimal effect" of the glass).
    glass_transmittance: float = 0.98
    glass_thickness_m: float = 0.004  # m, a common 4 mm sheet
    yaw_deg: float = 0.0  # deg, rotation of the pad about world z


@dataclasses.dataclass
class Ambient:
    """Daylight on open ground (no room): sun beam, isotropic sky, reflecting ground.

    Both the beam and the sky carry the sun's spectrum (a blackbody,
    aira_drake.light.spectra.SUN_TEMPERATURE_K); aira_drake.light.daylight gives the model.
    """

    # W/m^2, direct (beam) irradiance on a surface facing the sun, all wavelengths.
    # Clear noon sky: ~900; the "full sun" 1000 W/m^2 of AM1.5 is beam + sky on the
    # ground.
    sun_irradiance_w_m2: float = 0.0
    sun_elevation_deg: float = 45.0  # deg above the horizon, in [0, 90]
    sun_azimuth_deg: float = 0.0  # deg, from world +x towards +y
    # W/m^2, diffuse sky irradiance on a horizontal surface (isotropic sky radiance).
    sky_irradiance_w_m2: float = 0.0
    # Diffuse reflectance of the ground near 850 nm: asphalt ~0.1, concrete and dry
    # soil ~0.3, grass ~0.5 (vegetation reflects strongly past its 700 nm red edge).
    ground_albedo: float = 0.2


@dataclasses.dataclass
class Scene:
    """Everything optical and geometric about one environment."""

    description: str = ""  # free text: layout, sources, which paper figure
    room: Room | None = None
    boxes: list[Box] = dataclasses.field(default_factory=list)
    meshes: list[MeshObstacle] = dataclasses.field(default_factory=list)
    emitters: list[Emitter] = dataclasses.field(default_factory=list)
    station: Station | None = None
    # Named start points: name -> [x, y, z] or [x, y, z, yaw_deg] (m, m, m, deg).
    starts: dict[str, list[float]] = dataclasses.field(default_factory=dict)
    # Daylight; only for open scenes (no room): the model has no windows.
    ambient: Ambient | None = None


# ----------------------------------------------------------------------------------
# Raw-tree check against the schema (names the key path).
# ----------------------------------------------------------------------------------


@dataclasses.dataclass
class _Tagged:
    tag: str
    value: typing.Any


class _TagKeepingLoader(yaml.SafeLoader):
    pass


def _construct_tagged(loader, tag_suffix, node):
    if isinstance(node, yaml.MappingNode):
        value = loader.construct_mapping(node, deep=True)
    elif isinstance(node, yaml.SequenceNode):
        value = loader.construct_sequence(node, deep=True)
    else:
        value = loader.construct_scalar(node)
    return _Tagged(tag_suffix, value)


_TagKeepingLoader.add_multi_constructor("!", _construct_tagged)


def _type_name(schema) -> str:
    origin = typing.get_origin(schema)
    if origin in (list, typing.List):
        return f"a list of {_type_name(typing.get_args(schema)[0])}"
    if origin in (dict, typing.Dict):
        return f"a mapping to {_type_name(typing.get_args(schema)[1])}"
    if schema is float:
        return "a number"
    if schema is str:
        return "a string"
    if dataclasses.is_dataclass(schema):
        return f"a mapping ({schema.__name__})"
    return str(schema)


def check_yaml_tree(node, schema, path: str, file) -> None:
    """Raises SceneError where `node` (raw YAML) does not fit `schema`."""
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        options = [a for a in args if a is not type(None)]
        if node is None:
            if type(None) in args:
                return
            raise SceneError(file, path, f"missing value; expected {_type_name(options[0])}")
        if len(options) == 1:
            check_yaml_tree(node, options[0], path, file)
            return
        names = [o.__name__ for o in options]
        if isinstance(node, _Tagged):
            match = [o for o in options if o.__name__ == node.tag]
            if not match:
                raise SceneError(
                    file, path, f"unknown tag !{node.tag}; expected one of "
                    + ", ".join("!" + n for n in names))
            check_yaml_tree(node.value, match[0], path, file)
            return
        # Drake's loader takes an untagged mapping as the first option.
        check_yaml_tree(node, options[0], path, file)
        return
    if isinstance(node, _Tagged):
        raise SceneError(file, path, f"unexpected tag !{node.tag}; expected {_type_name(schema)}")
    if dataclasses.is_dataclass(schema):
        if node is None:
            return
        if not isinstance(node, dict):
            raise SceneError(file, path, f"expected {_type_name(schema)}, got {node!r}")
        hints = typing.get_type_hints(schema)
        for key, value in node.items():
            sub = f"{path}.{key}" if path else str(key)
            if key not in hints:
                raise SceneError(
                    file, sub, f"unknown key '{key}'; expected one of: "
                    + ", ".join(hints))
            check_yaml_tree(value, hints[key], sub, file)
        return
    if origin in (list, typing.List):
        if not isinstance(node, list):
            raise SceneError(file, path, f"expected {_type_name(schema)}, got {node!r}")
        for i, item in enumerate(node):
            check_yaml_tree(item, args[0], f"{path}[{i}]", file)
        return
    if origin in (dict, typing.Dict):
        if not isinstance(node, dict):
            raise SceneError(file, path, f"expected {_type_name(schema)}, got {node!r}")
        for key, value in node.items():
            check_yaml_tree(value, args[1], f"{path}.{key}", file)
        return
    if schema is float:
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            raise SceneError(file, path, f"expected a number, got {node!r}")
        if not math.isfinite(node):
            raise SceneError(file, path, f"expected a finite number, got {node!r}")
        return
    if schema is int:
        if isinstance(node, bool) or not isinstance(node, int):
            raise SceneError(file, path, f"expected an integer, got {node!r}")
        return
    if schema is bool:
        if not isinstance(node, bool):
            raise SceneError(file, path, f"expected true or false, got {node!r}")
        return
    if schema is str:
        if not isinstance(node, str):
            raise SceneError(file, path, f"expected a string, got {node!r}")
        return
    raise TypeError(f"schema type {schema} not handled at {path}")  # a bug, not input


# ----------------------------------------------------------------------------------
# Semantic validation.
# ----------------------------------------------------------------------------------


def _require_len(values, n, file, path):
    if len(values) != n:
        raise SceneError(file, path, f"expected {n} numbers, got {len(values)}")


def _require_reflectance(r, file, path):
    if not 0.0 <= r <= 1.0:
        raise SceneError(file, path, f"reflectance must lie in [0, 1], got {r}")


def _validate_pattern(pattern, file, path):
    if isinstance(pattern, Lambertian):
        given = [pattern.order is not None, pattern.half_power_angle_deg is not None]
        if sum(given) != 1:
            raise SceneError(file, path, "give exactly one of 'order' or "
                             "'half_power_angle_deg' for !Lambertian")
        if pattern.order is not None and pattern.order < 0:
            raise SceneError(file, f"{path}.order",
                             f"Lambertian order must be >= 0, got {pattern.order}")
        phi = pattern.half_power_angle_deg
        if phi is not None and not 0.0 < phi < 90.0:
            raise SceneError(file, f"{path}.half_power_angle_deg",
                             f"half-power angle must lie in (0, 90) deg, got {phi}")
    elif isinstance(pattern, Tabulated):
        a = np.asarray(pattern.angles_deg, float)
        v = np.asarray(pattern.relative_intensity, float)
        if len(a) < 2 or len(a) != len(v):
            raise SceneError(file, path, "angles_deg and relative_intensity need the same "
                             f"length >= 2, got {len(a)} and {len(v)}")
        if a[0] != 0.0 or a[-1] > 180.0 or np.any(np.diff(a) <= 0):
            raise SceneError(file, f"{path}.angles_deg", "angles must start at 0, increase "
                             "strictly and end at or below 180 deg")
        if np.any(v < 0) or not np.any(v > 0):
            raise SceneError(file, f"{path}.relative_intensity",
                             "values must be >= 0 and not all zero")
    elif isinstance(pattern, PaperSource):
        if pattern.name not in PAPER_SOURCE_NAMES:
            raise SceneError(file, f"{path}.name", f"unknown paper source '{pattern.name}'; "
                             "expected one of " + ", ".join(PAPER_SOURCE_NAMES))


def _validate_spectrum(spectrum, file, path):
    if isinstance(spectrum, Blackbody):
        if not spectrum.temperature_k > 0.0:
            raise SceneError(file, f"{path}.temperature_k",
                             f"temperature must be > 0 K, got {spectrum.temperature_k}")
    elif isinstance(spectrum, EmissionLine):
        if not 300.0 <= spectrum.peak_nm <= 1200.0:
            raise SceneError(file, f"{path}.peak_nm", "peak must lie in 300..1200 nm (the "
                             f"spectral grid), got {spectrum.peak_nm}")
        if not spectrum.fwhm_nm > 0.0:
            raise SceneError(file, f"{path}.fwhm_nm",
                             f"line width must be > 0 nm, got {spectrum.fwhm_nm}")


def _validate_ambient(scene: Scene, file):
    a = scene.ambient
    if scene.room is not None:
        raise SceneError(file, "ambient", "daylight is modelled for open scenes only "
                         "(no room); remove 'room' or 'ambient'")
    for key in ("sun_irradiance_w_m2", "sky_irradiance_w_m2"):
        if getattr(a, key) < 0.0:
            raise SceneError(file, f"ambient.{key}",
                             f"irradiance must be >= 0 W/m^2, got {getattr(a, key)}")
    if not 0.0 <= a.sun_elevation_deg <= 90.0:
        raise SceneError(file, "ambient.sun_elevation_deg",
                         f"elevation must lie in [0, 90] deg, got {a.sun_elevation_deg}")
    _require_reflectance(a.ground_albedo, file, "ambient.ground_albedo")


def rotation_rpy_deg(rpy_deg) -> np.ndarray:
    """R_WB for extrinsic roll-pitch-yaw in degrees (Drake's RollPitchYaw convention)."""
    r, p, y = np.radians(rpy_deg)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def point_inside_box(box: Box, p_W) -> bool:
    R = rotation_rpy_deg([0.0, 0.0, box.yaw_deg])
    p_B = R.T @ (np.asarray(p_W, float) - np.asarray(box.center, float))
    return bool(np.all(np.abs(p_B) < 0.5 * np.asarray(box.size, float)))


def load_mesh_obstacle(mesh: MeshObstacle):
    """The obstacle's trimesh in the world frame (mesh.file already resolved)."""
    import trimesh

    loaded = trimesh.load(mesh.file, force="mesh")
    T = np.eye(4)
    T[:3, :3] = rotation_rpy_deg(mesh.rpy_deg) * mesh.scale
    T[:3, 3] = mesh.position
    loaded.apply_transform(T)
    return loaded


def _validate(scene: Scene, file: Path) -> None:
    if scene.room is not None:
        _require_len(scene.room.min, 3, file, "room.min")
        _require_len(scene.room.max, 3, file, "room.max")
        lo, hi = np.asarray(scene.room.min), np.asarray(scene.room.max)
        if np.any(lo >= hi):
            raise SceneError(file, "room", f"room min {lo.tolist()} must be below max "
                             f"{hi.tolist()} on every axis")
        for face in ("floor", "ceiling", "walls"):
            _require_reflectance(getattr(scene.room.reflectance, face), file,
                                 f"room.reflectance.{face}")
    for i, box in enumerate(scene.boxes):
        _require_len(box.center, 3, file, f"boxes[{i}].center")
        _require_len(box.size, 3, file, f"boxes[{i}].size")
        if min(box.size) <= 0:
            raise SceneError(file, f"boxes[{i}].size", f"sizes must be > 0, got {box.size}")
        _require_reflectance(box.reflectance, file, f"boxes[{i}].reflectance")
    for i, mesh in enumerate(scene.meshes):
        _require_len(mesh.position, 3, file, f"meshes[{i}].position")
        _require_len(mesh.rpy_deg, 3, file, f"meshes[{i}].rpy_deg")
        if mesh.scale <= 0:
            raise SceneError(file, f"meshes[{i}].scale", f"scale must be > 0, got {mesh.scale}")
        _require_reflectance(mesh.reflectance, file, f"meshes[{i}].reflectance")
        resolved = (file.parent / mesh.file).resolve()
        if not mesh.file or not resolved.is_file():
            raise SceneError(file, f"meshes[{i}].file", f"mesh file '{mesh.file}' not found "
                             f"(paths are relative to the scene file)")
        mesh.file = str(resolved)
    for i, emitter in enumerate(scene.emitters):
        path = f"emitters[{i}]"
        _require_len(emitter.position, 3, file, f"{path}.position")
        _require_len(emitter.direction, 3, file, f"{path}.direction")
        if np.linalg.norm(emitter.direction) < 1e-12:
            raise SceneError(file, f"{path}.direction", "direction must have non-zero length")
        if emitter.radiant_power_w <= 0:
            raise SceneError(file, f"{path}.radiant_power_w",
                             f"radiant power must be > 0 W, got {emitter.radiant_power_w}")
        _validate_pattern(emitter.pattern, file, f"{path}.pattern")
        _validate_spectrum(emitter.spectrum, file, f"{path}.spectrum")
        p = np.asarray(emitter.position)
        if scene.room is not None and (np.any(p <= scene.room.min)
                                       or np.any(p >= scene.room.max)):
            raise SceneError(file, f"{path}.position", f"emitter at {p.tolist()} lies outside "
                             "the room")
        for j, box in enumerate(scene.boxes):
            if point_inside_box(box, p):
                raise SceneError(file, f"{path}.position", f"emitter at {p.tolist()} lies "
                                 f"inside obstacle boxes[{j}]")
        for j, mesh in enumerate(scene.meshes):
            solid = load_mesh_obstacle(mesh)
            if solid.is_watertight and bool(solid.contains(p[None, :])[0]):
                raise SceneError(file, f"{path}.position", f"emitter at {p.tolist()} lies "
                                 f"inside obstacle meshes[{j}]")
    if scene.station is not None:
        st = scene.station
        _require_len(st.position, 3, file, "station.position")
        _require_len(st.pad_size, 2, file, "station.pad_size")
        if min(st.pad_size) <= 0:
            raise SceneError(file, "station.pad_size", f"sizes must be > 0, got {st.pad_size}")
        if not 0.0 < st.glass_transmittance <= 1.0:
            raise SceneError(file, "station.glass_transmittance",
                             f"transmittance must lie in (0, 1], got {st.glass_transmittance}")
        if st.glass_thickness_m <= 0:
            raise SceneError(file, "station.glass_thickness_m", "thickness must be > 0")
    if scene.ambient is not None:
        _validate_ambient(scene, file)
    for name, start in scene.starts.items():
        if len(start) not in (3, 4):
            raise SceneError(file, f"starts.{name}", "expected [x, y, z] or "
                             f"[x, y, z, yaw_deg], got {start}")


def load_typed_yaml(file: Path, schema):
    """yaml_load_typed of a file, after a key-path-naming check of its raw tree."""
    if not file.is_file():
        raise SceneError(file, "", "file not found")
    text = file.read_text()
    try:
        raw = yaml.load(text, Loader=_TagKeepingLoader)
    except yaml.YAMLError as e:
        raise SceneError(file, "", f"not valid YAML: {e}") from None
    if raw is None:
        raw = {}
    check_yaml_tree(raw, schema, "", file)
    return yaml_load_typed(schema=schema, data=text)


def load_scene(path: str | Path) -> Scene:
    """Reads and validates a scene file; raises SceneError on any bad input."""
    file = Path(path)
    scene = load_typed_yaml(file, Scene)
    _validate(scene, file)
    return scene


def scene_content_hash(path: str | Path) -> str:
    """SHA-256 over the scene text and every mesh it references: a cache key."""
    file = Path(path)
    digest = hashlib.sha256(file.read_bytes())
    for mesh in load_scene(file).meshes:
        digest.update(Path(mesh.file).read_bytes())
    return digest.hexdigest()


def start_pose(scene: Scene, name: str, file: str | Path = "<scene>"):
    """(p_W [m], yaw [rad]) of a named start point."""
    if name not in scene.starts:
        raise SceneError(file, f"starts.{name}", "no such start; known: "
                         + (", ".join(scene.starts) or "none"))
    values = scene.starts[name]
    yaw_deg = values[3] if len(values) == 4 else 0.0
    return np.asarray(values[:3], float), math.radians(yaw_deg)
