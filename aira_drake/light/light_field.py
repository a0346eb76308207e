"""Light-field queries: irradiance at a point, maps on a horizontal grid, plots.

These are the library halves of ``scripts/irradiance.py`` and ``scripts/light_field.py``.
A map is the direct irradiance an ideal cosine receiver (or a given angular response)
sees on a horizontal square grid at one height, like the AIRA paper's "measured light
fields" figure (heat map plus X and Y cross-sections through the source), measured there
with a downward-facing photodiode.

Plotting uses matplotlib's Agg backend and only writes files.
"""

import dataclasses
from pathlib import Path

import numpy as np

from aira_drake.light import emitters as emitters_mod
from aira_drake.scene import schema as scene_mod
from aira_drake.scene.loading import load_scene
from aira_drake.scene.placement import rotation_rpy_deg
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.light_sources import scene_with_paper_source
from aira_drake.light.direct import direct_irradiance

NORMAL_MODES = ("down", "side")


# How point_irradiance gathers the reflections: the irradiance volume the landing
# simulation reads at every step, or the brute-force ray gather from the receiver.
REFLECTION_METHODS = ("fast", "reference")
DIRECT_ONLY = "direct_only"  # the "method" of a query without reflections (bounces 0)


def point_irradiance(scene: scene_mod.Scene, p_W, n_W, *, fov_deg: float = 90.0,
                     bounces: int = 3, method: str = "fast", cache_dir=None) -> dict:
    """Irradiance (W/m^2) on an ideal cosine receiver at p_W with normal n_W.

    Returns {"direct_w_m2": float, "reflected_w_m2": [per bounce], "total_w_m2": float,
    "bounces": K, "method": str}. ``bounces`` K > 0 adds the diffuse reflections of
    orders 1..K (reflections.ReflectionModel, default settings) gathered by ``method``:
    "fast", the irradiance volume, which is what the flight's photodiodes receive
    (ReflectionModel.reflected_irradiance), or "reference", the brute-force gather over
    every patch (reflected_irradiance_reference). With bounces 0, ``reflected_w_m2``
    is [] and "method" is DIRECT_ONLY. ``cache_dir`` holds the per-scene precomputation
    (None: not cached), keyed by what the transport depends on.
    """
    from aira_drake.light.scene_reflections import scene_reflections

    if bounces < 0:
        raise ValueError(f"bounces must be >= 0, got {bounces}")
    if method not in REFLECTION_METHODS:
        raise ValueError(f"method must be one of {REFLECTION_METHODS}, got {method!r}")
    geometry = SceneGeometry.from_scene(scene)
    sources = emitters_mod.emitters_from_scene(scene)
    p = np.asarray(p_W, float)[None, :]
    n = np.asarray(n_W, float)[None, :]
    direct = float(direct_irradiance(geometry, sources, p, n, fov_deg=fov_deg)[0])
    reflected: list[float] = []
    model = scene_reflections(geometry, sources, bounces, cache_dir=cache_dir)
    if model is not None:
        gather = (model.reflected_irradiance if method == "fast"
                  else model.reflected_irradiance_reference)
        reflected = [float(e) for e in gather(p, n, fov_deg=fov_deg)[:, 0]]
    return {"direct_w_m2": direct, "reflected_w_m2": reflected,
            "total_w_m2": direct + sum(reflected), "bounces": int(bounces),
            "method": method if bounces > 0 else DIRECT_ONLY}


def map_center_W(scene: scene_mod.Scene) -> np.ndarray:
    """xy of the map centre: the station, else the first emitter, else the origin."""
    if scene.station is not None:
        return np.asarray(scene.station.position[:2], float)
    if scene.emitters:
        return np.asarray(scene.emitters[0].position[:2], float)
    return np.zeros(2)


def receiver_normals(points_W, mode: str, center_xy) -> np.ndarray:
    """(N, 3) unit receiver normals: "down" faces -z; "side" faces horizontally toward
    center_xy (the station), +x where a point lies on the vertical through it."""
    points_W = np.asarray(points_W, float).reshape(-1, 3)
    if mode == "down":
        return np.tile([0.0, 0.0, -1.0], (len(points_W), 1))
    if mode == "side":
        h = np.zeros_like(points_W)
        h[:, :2] = np.asarray(center_xy, float) - points_W[:, :2]
        r = np.linalg.norm(h, axis=1)
        on_axis = r < 1e-12
        h[on_axis] = [1.0, 0.0, 0.0]
        r[on_axis] = 1.0
        return h / r[:, None]
    raise ValueError(f"normal must be one of {NORMAL_MODES}, got {mode!r}")


@dataclasses.dataclass
class LightFieldMap:
    """Direct irradiance on a horizontal grid and two cross-sections through the centre.

    irradiance_w_m2[i, j] is at (x_m[j], y_m[i], height_m).
    """

    x_m: np.ndarray  # (nx,) m, world x of grid columns
    y_m: np.ndarray  # (ny,) m, world y of grid rows
    height_m: float  # m, world z of the grid
    normal: str  # "down" | "side"
    irradiance_w_m2: np.ndarray  # (ny, nx) W/m^2
    center_xy: np.ndarray  # (2,) m, the cross-sections pass through it
    section_s_m: np.ndarray  # (K,) m, offset from the centre along the section
    x_section_w_m2: np.ndarray  # (K,) W/m^2 along x through the centre
    y_section_w_m2: np.ndarray  # (K,) W/m^2 along y through the centre
    label: str = ""

    def peak(self) -> tuple[float, np.ndarray]:
        """(W/m^2, (3,) m world point) of the largest grid value."""
        i, j = np.unravel_index(np.argmax(self.irradiance_w_m2), self.irradiance_w_m2.shape)
        return (float(self.irradiance_w_m2[i, j]),
                np.array([self.x_m[j], self.y_m[i], self.height_m]))


def light_field_map(geometry: SceneGeometry, sources, center_xy, *, height_m: float,
                    normal: str = "down", extent_m: float = 1.0, resolution: int = 101,
                    section_samples: int = 401, fov_deg: float = 90.0,
                    label: str = "") -> LightFieldMap:
    """The map on the square [c - extent, c + extent]^2 at z = height_m.

    Args:
        center_xy: (2,) m, centre of the square (the station).
        extent_m: m, half-width of the square.
        resolution: grid points per side.
    """
    if extent_m <= 0 or resolution < 2:
        raise ValueError("extent_m must be > 0 and resolution >= 2")
    c = np.asarray(center_xy, float)
    s_grid = np.linspace(-extent_m, extent_m, resolution)
    X, Y = np.meshgrid(c[0] + s_grid, c[1] + s_grid)  # rows: y, columns: x
    pts = np.stack([X.ravel(), Y.ravel(), np.full(X.size, height_m)], axis=1)
    E = direct_irradiance(geometry, sources, pts, receiver_normals(pts, normal, c),
                          fov_deg=fov_deg).reshape(X.shape)
    s = np.linspace(-extent_m, extent_m, section_samples)
    zeros, z = np.zeros_like(s), np.full_like(s, height_m)
    sections = []
    for pts_s in (np.stack([c[0] + s, c[1] + zeros, z], 1),
                  np.stack([c[0] + zeros, c[1] + s, z], 1)):
        sections.append(direct_irradiance(geometry, sources, pts_s,
                                          receiver_normals(pts_s, normal, c),
                                          fov_deg=fov_deg))
    return LightFieldMap(c[0] + s_grid, c[1] + s_grid, float(height_m), normal, E, c, s,
                         sections[0], sections[1], label)


def scene_light_field(scene: scene_mod.Scene, **kwargs) -> LightFieldMap:
    """light_field_map for a whole scene, centred on its station."""
    return light_field_map(SceneGeometry.from_scene(scene),
                           emitters_mod.emitters_from_scene(scene), map_center_W(scene),
                           **kwargs)


def compare_paper_sources(scene: scene_mod.Scene, **kwargs) -> list[LightFieldMap]:
    """One map per paper light source (scene_mod.PAPER_SOURCE_NAMES order), the scene's
    landing light radiating as each in turn (scene.light_sources)."""
    geometry = SceneGeometry.from_scene(scene)
    maps = []
    for name in scene_mod.PAPER_SOURCE_NAMES:
        variant = scene_with_paper_source(scene, name)
        maps.append(light_field_map(geometry, emitters_mod.emitters_from_scene(variant),
                                    map_center_W(scene), label=name, **kwargs))
    return maps


# ----------------------------------------------------------------------------------
# Plots.
# ----------------------------------------------------------------------------------


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _draw_map(ax, fmap: LightFieldMap, station, fig):
    ext = [fmap.x_m[0], fmap.x_m[-1], fmap.y_m[0], fmap.y_m[-1]]
    im = ax.imshow(fmap.irradiance_w_m2, origin="lower", extent=ext, cmap="inferno",
                   aspect="equal")
    fig.colorbar(im, ax=ax, label="W/m$^2$", shrink=0.85)
    if station is not None:
        half = 0.5 * np.asarray(station.pad_size, float)
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * half
        R = rotation_rpy_deg([0.0, 0.0, station.yaw_deg])[:2, :2]
        xy = corners @ R.T + np.asarray(station.position[:2], float)
        ax.plot(xy[:, 0], xy[:, 1], color="cyan", lw=0.8, label="glass pad")
    ax.axhline(fmap.center_xy[1], color="w", lw=0.5, ls=":")
    ax.axvline(fmap.center_xy[0], color="w", lw=0.5, ls=":")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _draw_sections(ax, fmap: LightFieldMap):
    ax.plot(fmap.section_s_m, fmap.x_section_w_m2, label="X section (y = station)")
    ax.plot(fmap.section_s_m, fmap.y_section_w_m2, "--", label="Y section (x = station)")
    ax.set_xlabel("offset from station (m)")
    ax.set_ylabel("irradiance (W/m$^2$)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def plot_light_field(fmap: LightFieldMap, path, *, station=None, title: str = "") -> Path:
    """Heat map plus X and Y cross-sections, written to ``path`` (PNG)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    _draw_map(axes[0], fmap, station, fig)
    axes[0].set_title(title or f"direct irradiance at z = {fmap.height_m:g} m "
                      f"({fmap.normal}-facing receiver)", fontsize=9)
    for ax, values, axis in ((axes[1], fmap.x_section_w_m2, "X"),
                             (axes[2], fmap.y_section_w_m2, "Y")):
        ax.plot(fmap.section_s_m, values)
        ax.set_title(f"{axis} cross-section through the station", fontsize=9)
        ax.set_xlabel(f"{axis.lower()} offset from station (m)")
        ax.set_ylabel("irradiance (W/m$^2$)")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_source_comparison(maps: list[LightFieldMap], path, *, station=None) -> Path:
    """One column per source: heat map above its X/Y cross-sections (PNG)."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(maps), figsize=(4.6 * len(maps), 8.2), squeeze=False)
    for k, fmap in enumerate(maps):
        _draw_map(axes[0, k], fmap, station, fig)
        axes[0, k].set_title(f"{fmap.label}: z = {fmap.height_m:g} m, {fmap.normal}",
                             fontsize=9)
        _draw_sections(axes[1, k], fmap)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def run_light_field(scene_path, *, height_m: float, normal: str = "down",
                    extent_m: float = 1.0, out=None, compare_sources: bool = False,
                    resolution: int = 101) -> str:
    """What scripts/light_field.py does; returns its one-line summary."""
    scene = load_scene(scene_path)
    kwargs = dict(height_m=height_m, normal=normal, extent_m=extent_m,
                  resolution=resolution)
    if compare_sources:
        out = Path(out or "light_field_sources.png")
        maps = compare_paper_sources(scene, **kwargs)
        plot_source_comparison(maps, out, station=scene.station)
        parts = []
        for fmap in maps:
            value, where = fmap.peak()
            parts.append(f"{fmap.label} {value:.4g} W/m^2 at ({where[0]:.2f}, {where[1]:.2f})")
        return "peaks: " + "; ".join(parts) + f"; wrote {out}"
    out = Path(out or "light_field.png")
    fmap = scene_light_field(scene, **kwargs)
    plot_light_field(fmap, out, station=scene.station)
    value, where = fmap.peak()
    return (f"peak {value:.4g} W/m^2 at ({where[0]:.3f}, {where[1]:.3f}, {where[2]:.3f}) m "
            f"({normal}-facing receiver); wrote {out}")
