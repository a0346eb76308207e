"""Our emitters as Mitsuba 3 emitter plugins (aira_drake.light.mitsuba_scene puts them
into its scenes): radiation patterns, the pad glass, and the scalar_rgb plugin
(the llvm_ad_rgb one is aira_drake.light.mitsuba_emitters_jit).

Why a plugin: Mitsuba has no goniometric point source (``point`` is isotropic, ``spot``
a smoothstep cone under 90 deg, ``projector`` a textured frustum). Our transport treats
every source as a point; the exact counterpart is a point source whose
``sample_direction`` (what the path tracer's next-event estimation calls at every
surface vertex) returns I(u) / d^2 towards the vertex: a delta source needs no
direction sampling, so nothing is approximated there. (A tiny emissive disk is exact
only for m = 1, only to O((a/d)^2), and cannot carry the glass factor.)
``sample_ray`` (light tracers only) draws u from a piecewise-constant density in
cos(theta) and weights by I(u) / pdf(u): unbiased, the density being positive
wherever I is. ``!Lambertian`` is written out here, I = (m + 1) / (2 pi) P cos^m
(optics.md); ``!Tabulated`` is linear in angle, normalised here by the exact segment
integral; the paper sources use the project's definitions (aira_drake.light.emitters),
tabulated every 1.8e-3 deg (numpy per call would triple the render time).

The station glass: our transport multiplies a source-to-point leg by the glass
transmittance where it crosses the pad rectangle (aira_drake.light.direct, and so the
reflections' bounce 0) and leaves the glass out of the reflected legs and the optical
mesh. Here the emitter multiplies its intensity by the same factor along every
direction that crosses the pad's top face, and the glass is no shape: the same
treatment, as the source lies below the glass.

Frames: world W, z up, metres; intensity W/sr.
"""

from __future__ import annotations

import bisect
import dataclasses
import functools
import math

import numpy as np

from aira_drake.light import emitters as emitters_mod
from aira_drake.light.mitsuba_variants import MITSUBA_VARIANT, import_mitsuba
from aira_drake.scene import schema as scene_mod

# Points in theta (0 .. pi) at which a paper source's pattern is tabulated for the
# plugin, linear in between: 6 x 2^14 steps of 1.8e-3 deg, so that the IR bulb's kinks
# (90 and 120 deg) are grid points. Within 1e-7 of the peak intensity
# (tests/core/test_mitsuba_reference.py).
PATTERN_TABLE_POINTS = 6 * 2**14 + 1

# sample_ray's direction density: bins in cos(theta), and the share of a uniform
# density mixed in so that the density is positive wherever the intensity is.
_SAMPLING_BINS = 2048
_SAMPLING_UNIFORM_SHARE = 0.05


# ----------------------------------------------------------------------------------
# Radiation patterns as scalar functions of cos(theta).
# ----------------------------------------------------------------------------------


def lambertian_intensity_per_watt(order: float):
    """cos(theta) -> I / P = (m + 1) / (2 pi) cos^m(theta), 0 behind (optics.md)."""
    m = float(order)
    k = (m + 1.0) / (2.0 * math.pi)

    def intensity(cos_theta: float) -> float:
        return k * cos_theta**m if cos_theta > 0.0 else 0.0

    return intensity


def tabulated_intensity_per_watt(angles_deg, relative_intensity):
    """cos(theta) -> I / P for a table linear in angle, 0 past its last angle.

    On a segment I = a + b theta, and integral (a + b theta) sin(theta) dtheta =
    -a cos(theta) + b (sin(theta) - theta cos(theta)): the normalisation
    2 pi integral I sin(theta) dtheta = 1 is exact.
    """
    t = [math.radians(a) for a in angles_deg]
    v = [float(x) for x in relative_intensity]
    total = 0.0
    for t0, t1, v0, v1 in zip(t[:-1], t[1:], v[:-1], v[1:]):
        b = (v1 - v0) / (t1 - t0)
        a = v0 - b * t0

        def antiderivative(x, a=a, b=b):
            return -a * math.cos(x) + b * (math.sin(x) - x * math.cos(x))

        total += antiderivative(t1) - antiderivative(t0)
    scale = 1.0 / (2.0 * math.pi * total)

    def intensity(cos_theta: float) -> float:
        theta = math.acos(min(1.0, max(-1.0, cos_theta)))
        if theta > t[-1]:
            return 0.0
        i = min(max(bisect.bisect_right(t, theta) - 1, 0), len(t) - 2)
        w = (theta - t[i]) / (t[i + 1] - t[i])
        return scale * ((1.0 - w) * v[i] + w * v[i + 1])

    return intensity


def lambertian_order_of(pattern_config) -> float | None:
    """m of a !Lambertian pattern (given as order or half-power angle), else None."""
    if not isinstance(pattern_config, scene_mod.Lambertian):
        return None
    if pattern_config.order is not None:
        return float(pattern_config.order)
    phi = math.radians(pattern_config.half_power_angle_deg)
    return -math.log(2.0) / math.log(math.cos(phi))


def pattern_intensity_per_watt(pattern_config, point_emitter=None):
    """cos(theta) -> I / P [W/sr / W] for a scene pattern: Lambertian and Tabulated
    written out here; a PaperSource from `point_emitter` (emitters.PointEmitter), the
    project's definition of the paper's light fields."""
    if isinstance(pattern_config, scene_mod.Lambertian):
        return lambertian_intensity_per_watt(lambertian_order_of(pattern_config))
    if isinstance(pattern_config, scene_mod.Tabulated):
        return tabulated_intensity_per_watt(pattern_config.angles_deg,
                                            pattern_config.relative_intensity)
    if point_emitter is None:
        raise ValueError(f"pattern {pattern_config!r} needs its PointEmitter")
    # The project's pattern sampled on PATTERN_TABLE_POINTS in theta, linear in
    # between: numpy per call would cost 25 us of every 30 us shadow ray.
    theta = np.linspace(0.0, math.pi, PATTERN_TABLE_POINTS)
    table = np.asarray(point_emitter.pattern.intensity_per_watt(theta), float).tolist()
    steps = (PATTERN_TABLE_POINTS - 1) / math.pi
    last = PATTERN_TABLE_POINTS - 2

    def intensity(cos_theta: float) -> float:
        x = math.acos(min(1.0, max(-1.0, cos_theta))) * steps
        i = min(int(x), last)
        w = x - i
        return (1.0 - w) * table[i] + w * table[i + 1]

    return intensity


@dataclasses.dataclass(frozen=True)
class GlassPad:
    """The station's glass top face as a transmission factor on source directions."""

    center_W: tuple  # (3,) m, centre of the top face
    half_size: tuple  # (2,) m, half of pad_size along the pad's x and y
    yaw_rad: float  # rad, pad rotation about z
    transmittance: float  # in (0, 1]

    @classmethod
    def from_station(cls, station) -> "GlassPad | None":
        if station is None:
            return None
        return cls(tuple(float(c) for c in station.position),
                   (0.5 * station.pad_size[0], 0.5 * station.pad_size[1]),
                   math.radians(station.yaw_deg), float(station.glass_transmittance))

    def factor(self, p_W, u_W) -> float:
        """Transmission along the ray p_W + t u_W, t >= 0 (1 if it misses the pad)."""
        if u_W[2] == 0.0:
            return 1.0
        cx, cy, cz = self.center_W
        t = (cz - p_W[2]) / u_W[2]
        if t < 0.0:
            return 1.0
        hx = p_W[0] + t * u_W[0] - cx
        hy = p_W[1] + t * u_W[1] - cy
        c, s = self._cos_sin
        inside = (abs(c * hx + s * hy) <= self.half_size[0]
                  and abs(-s * hx + c * hy) <= self.half_size[1])
        return self.transmittance if inside else 1.0

    @functools.cached_property
    def _cos_sin(self) -> tuple:
        return math.cos(self.yaw_rad), math.sin(self.yaw_rad)


# ----------------------------------------------------------------------------------
# The emitter plugin.
# ----------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class PointPatternSource:
    """What the plugin radiates: a point source with an axially symmetric pattern."""

    p_WS: tuple  # (3,) m, source position
    axis_W: tuple  # (3,) unit pattern axis
    radiant_power_w: float  # W
    intensity_per_watt: object  # cos(theta) -> I / P [W/sr / W]
    glass: GlassPad | None = None  # the station glass above the source, if any
    # m of a Lambertian pattern (None: another pattern): the vectorised plugin writes
    # cos^m out instead of interpolating a table
    lambertian_order: float | None = None

    def intensity_w_sr(self, u_W) -> float:
        """W/sr radiated along the unit direction u_W, glass included."""
        c = u_W[0] * self.axis_W[0] + u_W[1] * self.axis_W[1] + u_W[2] * self.axis_W[2]
        value = self.radiant_power_w * self.intensity_per_watt(c)
        if value > 0.0 and self.glass is not None:
            value *= self.glass.factor(self.p_WS, u_W)
        return value


def _frame(axis):
    """Two unit vectors completing the unit `axis` to a right-handed frame."""
    a = np.asarray(axis, float)
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(helper, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(a, t1)


def _cos_theta_sampling_table(source: PointPatternSource):
    """(cdf (B + 1,), probability (B,)) of sample_ray's density over B bins in
    cos(theta): each bin weighted by the largest of 9 intensities across it, mixed
    with a uniform share so that it is positive wherever I may be."""
    probe = np.linspace(-1.0, 1.0, 8 * _SAMPLING_BINS + 1)
    values = np.array([source.intensity_per_watt(c) for c in probe])
    per_bin = np.maximum(values[:-1].reshape(-1, 8).max(axis=1), values[8::8])
    share = _SAMPLING_UNIFORM_SHARE
    probability = (1.0 - share) * per_bin / per_bin.sum() + share / _SAMPLING_BINS
    return np.concatenate([[0.0], np.cumsum(probability)]), probability


@functools.cache
def _emitter_class():
    """The scalar_rgb mi.Emitter subclass (defined once mitsuba is imported)."""
    mi = import_mitsuba(MITSUBA_VARIANT)

    class PointPatternEmitter(mi.Emitter):
        """Delta-position emitter radiating a PointPatternSource (see module doc)."""

        def __init__(self, props, source: PointPatternSource):
            super().__init__(props)
            self.source = source
            self.m_flags = mi.EmitterFlags.DeltaPosition
            self.m_needs_sample_3 = False
            self._p = mi.Point3f(*source.p_WS)
            self._zero_n = mi.Normal3f(0.0)
            self._zero_uv = mi.Point2f(0.0)
            self._t1, self._t2 = _frame(source.axis_W)
            self._cdf, self._bin_probability = _cos_theta_sampling_table(source)

        # -- next-event estimation: the path tracer's only use of a delta emitter
        def sample_direction(self, it, sample, active=True):
            qx, qy, qz = it.p
            sx, sy, sz = self.source.p_WS
            dx, dy, dz = sx - qx, sy - qy, sz - qz
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = 1.0 / dist
            u = (-dx * inv, -dy * inv, -dz * inv)  # leaving the source
            value = self.source.intensity_w_sr(u) * inv * inv
            ds = mi.DirectionSample3f(self._p, self._zero_n, self._zero_uv, it.time, 1.0,
                                      True, mi.Vector3f(dx * inv, dy * inv, dz * inv),
                                      dist, self)
            return ds, mi.Color3f(value)

        def pdf_direction(self, it, ds, active=True):
            return 0.0

        def eval_direction(self, it, ds, active=True):
            return mi.Color3f(0.0)

        def eval(self, si, active=True):
            return mi.Color3f(0.0)  # a point is never hit

        # -- light tracing
        def sample_ray(self, time_, sample1, sample2, sample3, active=True):
            u_W, pdf_sr = self._sample_unit_direction(sample2[0], sample2[1])
            weight = self.source.intensity_w_sr(u_W) / pdf_sr
            ray = mi.Ray3f(self._p, mi.Vector3f(*u_W), time_, mi.Color0f())
            return ray, mi.Color3f(weight)

        def _sample_unit_direction(self, xi_mu: float, xi_phi: float):
            """(unit direction, density per steradian) from two uniform numbers."""
            k = min(int(np.searchsorted(self._cdf, xi_mu, side="right")) - 1,
                    _SAMPLING_BINS - 1)
            within = (xi_mu - self._cdf[k]) / (self._cdf[k + 1] - self._cdf[k])
            bin_width = 2.0 / _SAMPLING_BINS
            mu = -1.0 + (k + min(within, 1.0)) * bin_width
            phi = 2.0 * math.pi * xi_phi
            s = math.sqrt(max(0.0, 1.0 - mu * mu))
            a, t1, t2 = self.source.axis_W, self._t1, self._t2
            u_W = tuple(mu * a[i] + s * (math.cos(phi) * t1[i] + math.sin(phi) * t2[i])
                        for i in range(3))
            pdf_sr = self._bin_probability[k] / bin_width / (2.0 * math.pi)
            return u_W, pdf_sr

        def sample_position(self, time_, sample, active=True):
            ps = mi.PositionSample3f(self._p, mi.Normal3f(*self.source.axis_W),
                                     self._zero_uv, time_, 1.0, True)
            return ps, 1.0

        def pdf_position(self, ps, active=True):
            return 1.0

        def sample_wavelengths(self, si, sample, active=True):
            return mi.Color0f(), mi.Color3f(1.0)

        def bbox(self):
            return mi.ScalarBoundingBox3f(mi.ScalarPoint3f(*self.source.p_WS))

        def traverse(self, callback):
            pass

        def to_string(self):
            return (f"PointPatternEmitter[p={self.source.p_WS}, axis={self.source.axis_W}, "
                    f"P={self.source.radiant_power_w} W]")

    return PointPatternEmitter


def sources_from_scene(scene: scene_mod.Scene) -> list[PointPatternSource]:
    """One PointPatternSource per scene emitter, the station glass attached."""
    glass = GlassPad.from_station(scene.station)
    out = []
    for config, point in zip(scene.emitters, emitters_mod.emitters_from_scene(scene)):
        axis = np.asarray(config.direction, float)
        axis /= np.linalg.norm(axis)
        out.append(PointPatternSource(
            tuple(float(x) for x in config.position), tuple(float(x) for x in axis),
            float(config.radiant_power_w),
            pattern_intensity_per_watt(config.pattern, point), glass,
            lambertian_order_of(config.pattern)))
    return out
