"""A project scene in Mitsuba 3, the independent renderer our light transport is
checked against (aira_drake.evaluation.mitsuba_comparison measures in it).

Mitsuba (PyPI ``mitsuba``, variant ``scalar_rgb``, CPU) is imported inside functions,
so the core imports without it. Everything is gray: the RGB channels carry the same
broadband value, and a receiver reads W/m^2. :func:`mitsuba_scene_dict` builds
- the room's six faces as ``rectangle`` shapes facing into the room with the floor,
  ceiling and wall reflectances (``diffuse`` is one-sided: light arriving from behind
  a face is absorbed, as behind our opaque surfaces);
- boxes as ``cube`` shapes (outward normals), scaled and yawed about z;
- mesh obstacles as Mitsuba meshes of the file (trimesh), posed by roll-pitch-yaw and
  scale, inside-out files turned outward;
- each emitter as a point source radiating the scene pattern's exact intensity, a
  Python emitter plugin (:func:`point_pattern_emitter`).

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

The receiver (:func:`receiver_shape`): an ``irradiancemeter`` on a one-sided ``disk``
of radius RECEIVER_RADIUS_M facing the normal, an ideal cosine receiver. Its mean
irradiance differs from the point value by the field's curvature over the disk, a
relative O((a/L)^2) with L the distance to the nearest surface or source (>= 0.1 m for
the receivers we compare): < 1e-4 for a = 1 mm. Its BSDF is black, so it absorbs what
falls on it: 3e-4 sr seen from 0.1 m, negligible.

Frames: world W, z up, metres; irradiance W/m^2.
"""

from __future__ import annotations

import bisect
import dataclasses
import functools
import math

import numpy as np

from aira_drake.light import emitters as emitters_mod
from aira_drake.scene import schema as scene_mod

# The variants the adapter supports. scalar_rgb: one path at a time, needs nothing but
# the wheel (the default, and what CI uses). llvm_ad_rgb: vectorised over all samples
# of a render and JIT-compiled by Dr.Jit's LLVM backend, which needs a libLLVM that
# selects llvm.maximum on x86: LLVM 15 aborts the process ("Cannot select fmaximum"),
# 14 is refused as too old, 19 works (Debian 12: apt-get install libllvm19; Dr.Jit
# finds it, or set DRJIT_LIBLLVM_PATH). See llvm_variant_works.
MITSUBA_VARIANT = "scalar_rgb"
JIT_VARIANT = "llvm_ad_rgb"
SUPPORTED_VARIANTS = (MITSUBA_VARIANT, JIT_VARIANT)

# m, radius of the irradiance-meter disk (see the module docstring for the bias).
RECEIVER_RADIUS_M = 1e-3

# Sampler of the receiver renders: correlated multi-jittered sampling (Kensler 2013)
# draws its values as a function of (seed, sample index, dimension), so renders of
# different max_depth with one seed share their paths (see mitsuba_comparison), and a
# seed permutes the strata independently. It rounds the sample count up to m x n
# strata (5000 -> 5040). Measured on a point source above a plane, first bounce,
# 4096 samples x 8 seeds: standard error 0.001 % against 0.36 % with `independent`.
RECEIVER_SAMPLER = "multijitter"

# Points in theta (0 .. pi) at which a paper source's pattern is tabulated for the
# plugin, linear in between: 6 x 2^14 steps of 1.8e-3 deg, so that the IR bulb's kinks
# (90 and 120 deg) are grid points. Within 1e-7 of the peak intensity
# (tests/core/test_mitsuba_reference.py).
PATTERN_TABLE_POINTS = 6 * 2**14 + 1

# sample_ray's direction density: bins in cos(theta), and the share of a uniform
# density mixed in so that the density is positive wherever the intensity is.
_SAMPLING_BINS = 2048
_SAMPLING_UNIFORM_SHARE = 0.05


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


def _pattern_table(source: PointPatternSource) -> np.ndarray:
    """(PATTERN_TABLE_POINTS,) I / P [W/sr / W] at theta = 0 .. pi in equal steps:
    what the vectorised plugin interpolates linearly for a pattern other than a
    Lambertian (the scalar function at the grid points; as fine as the scalar
    plugin's own table of a paper source)."""
    theta = np.linspace(0.0, math.pi, PATTERN_TABLE_POINTS)
    return np.array([source.intensity_per_watt(c) for c in np.cos(theta)], np.float64)


@functools.cache
def _jit_emitter_class():
    """The JIT_VARIANT mi.Emitter subclass: the same source as _emitter_class, written
    in Dr.Jit arrays (each method gets every lane of a render at once)."""
    mi = import_mitsuba(JIT_VARIANT)
    import drjit as dr

    class PointPatternEmitterJit(mi.Emitter):
        """Delta-position emitter radiating a PointPatternSource, vectorised."""

        def __init__(self, props, source: PointPatternSource):
            super().__init__(props)
            self.source = source
            self.m_flags = mi.EmitterFlags.DeltaPosition
            self.m_needs_sample_3 = False
            self._p_scalar = mi.ScalarPoint3f(*source.p_WS)
            self._axis = mi.ScalarVector3f(*source.axis_W)
            t1, t2 = _frame(source.axis_W)
            self._t1, self._t2 = mi.ScalarVector3f(*t1), mi.ScalarVector3f(*t2)
            self._order = source.lambertian_order
            if self._order is None:
                self._table = mi.Float(_pattern_table(source))
            cdf, probability = _cos_theta_sampling_table(source)
            self._bins = mi.DiscreteDistribution(mi.Float(probability))

        def _intensity_w_sr(self, u_W):
            """W/sr along the unit directions u_W (leaving the source), glass included."""
            c = dr.dot(u_W, self._axis)
            if self._order is not None:
                k = (self._order + 1.0) / (2.0 * math.pi)
                m = self._order
                # an integer order as products (exact), else exp(m log c)
                power = (dr.power(c, int(m)) if m == int(m)
                         else dr.power(dr.maximum(c, 1e-30), m))
                per_watt = dr.select(c > 0.0, k * power, 0.0)
            else:
                steps = (PATTERN_TABLE_POINTS - 1) / math.pi
                x = dr.acos(dr.clip(c, -1.0, 1.0)) * steps
                i = dr.minimum(mi.UInt32(x), PATTERN_TABLE_POINTS - 2)
                w = x - mi.Float(i)
                per_watt = ((1.0 - w) * dr.gather(mi.Float, self._table, i)
                            + w * dr.gather(mi.Float, self._table, i + 1))
            value = self.source.radiant_power_w * per_watt
            glass = self.source.glass
            if glass is not None:
                cx, cy, cz = glass.center_W
                t = (cz - self.source.p_WS[2]) / dr.select(u_W.z != 0.0, u_W.z, 1.0)
                hx = self.source.p_WS[0] + t * u_W.x - cx
                hy = self.source.p_WS[1] + t * u_W.y - cy
                cs, sn = math.cos(glass.yaw_rad), math.sin(glass.yaw_rad)
                inside = ((u_W.z != 0.0) & (t >= 0.0)
                          & (dr.abs(cs * hx + sn * hy) <= glass.half_size[0])
                          & (dr.abs(-sn * hx + cs * hy) <= glass.half_size[1]))
                value = dr.select(inside, glass.transmittance * value, value)
            return value

        # -- next-event estimation: the path tracer's only use of a delta emitter
        def sample_direction(self, it, sample, active=True):
            to_source = mi.Point3f(self._p_scalar) - it.p
            dist = dr.norm(to_source)
            inv = dr.rcp(dist)
            d = to_source * inv
            value = self._intensity_w_sr(-d) * inv * inv
            ds = dr.zeros(mi.DirectionSample3f)
            ds.p = mi.Point3f(self._p_scalar)
            ds.time = it.time
            ds.pdf = 1.0
            ds.delta = True
            ds.d = d
            ds.dist = dist
            ds.emitter = mi.EmitterPtr(self)
            return ds, mi.Color3f(dr.select(active, value, 0.0))

        def pdf_direction(self, it, ds, active=True):
            return mi.Float(0.0)

        def eval_direction(self, it, ds, active=True):
            return mi.Color3f(0.0)

        def eval(self, si, active=True):
            return mi.Color3f(0.0)  # a point is never hit

        # -- light tracing: the density of the scalar plugin, by its discrete bins
        def sample_ray(self, time_, sample1, sample2, sample3, active=True):
            k, within, bin_probability = self._bins.sample_reuse_pmf(sample2.x, active)
            bin_width = 2.0 / _SAMPLING_BINS
            mu = -1.0 + (mi.Float(k) + within) * bin_width
            phi = 2.0 * math.pi * sample2.y
            s = dr.safe_sqrt(1.0 - mu * mu)
            u_W = (mu * mi.Vector3f(self._axis)
                   + s * (dr.cos(phi) * mi.Vector3f(self._t1)
                          + dr.sin(phi) * mi.Vector3f(self._t2)))
            pdf_sr = bin_probability / bin_width / (2.0 * math.pi)
            weight = self._intensity_w_sr(u_W) / pdf_sr
            ray = mi.Ray3f(mi.Point3f(self._p_scalar), u_W, time_, mi.Color0f())
            return ray, mi.Color3f(dr.select(active, weight, 0.0))

        def sample_position(self, time_, sample, active=True):
            ps = dr.zeros(mi.PositionSample3f)
            ps.p = mi.Point3f(self._p_scalar)
            ps.n = mi.Normal3f(self._axis)
            ps.time = time_
            ps.pdf = 1.0
            ps.delta = True
            return ps, mi.Float(1.0)

        def pdf_position(self, ps, active=True):
            return mi.Float(1.0)

        def sample_wavelengths(self, si, sample, active=True):
            return mi.Color0f(), mi.Color3f(1.0)

        def bbox(self):
            return mi.ScalarBoundingBox3f(self._p_scalar)

        def traverse(self, callback):
            pass

        def to_string(self):
            return (f"PointPatternEmitterJit[p={self.source.p_WS}, "
                    f"axis={self.source.axis_W}, P={self.source.radiant_power_w} W]")

    return PointPatternEmitterJit


def point_pattern_emitter(source: PointPatternSource, variant: str = MITSUBA_VARIANT):
    """A Mitsuba emitter object radiating `source` (goes into a scene dict as is)."""
    mi = import_mitsuba(variant)
    cls = _jit_emitter_class() if variant == JIT_VARIANT else _emitter_class()
    return cls(mi.Properties(), source)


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
