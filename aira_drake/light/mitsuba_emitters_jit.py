"""The llvm_ad_rgb counterpart of aira_drake.light.mitsuba_emitters' scalar plugin:
the same point source, pattern and glass, written in Dr.Jit arrays, so that each
method gets every lane of a render at once (a Python plugin of a JIT variant is traced
once into the compiled kernel). A Lambertian is written out as in the scalar plugin;
any other pattern is read, linearly, from the scalar function tabulated at
PATTERN_TABLE_POINTS angles (as fine as the scalar plugin's own table of a paper
source). tests/core/test_mitsuba_reference.py checks it against the scalar plugin.

Frames: world W, z up, metres; intensity W/sr.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from aira_drake.light.mitsuba_emitters import (_SAMPLING_BINS, PATTERN_TABLE_POINTS,
                                               PointPatternSource,
                                               _cos_theta_sampling_table, _frame)
from aira_drake.light.mitsuba_variants import JIT_VARIANT, import_mitsuba


def _pattern_table(source: PointPatternSource) -> np.ndarray:
    """(PATTERN_TABLE_POINTS,) I / P [W/sr / W] at theta = 0 .. pi in equal steps:
    what the vectorised plugin interpolates linearly for a pattern other than a
    Lambertian (the scalar function at the grid points; as fine as the scalar
    plugin's own table of a paper source)."""
    theta = np.linspace(0.0, math.pi, PATTERN_TABLE_POINTS)
    return np.array([source.intensity_per_watt(c) for c in np.cos(theta)], np.float64)


@functools.cache
def jit_emitter_class():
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
            _, probability = _cos_theta_sampling_table(source)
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
