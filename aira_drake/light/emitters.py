"""Point light sources with axially symmetric radiation patterns, as plain numpy.

A pattern gives the radiant intensity per watt of radiant power, I(theta) / P
[W/sr per W], at the angle theta off the source axis (0 .. pi), normalised so that

    2 pi * integral_0^pi I(theta) / P * sin(theta) dtheta = 1.

The sources are point sources: every source here is a few centimetres across, the
receivers are tens of centimetres or more away (far field).

Patterns:
- :class:`LambertianPattern`, the generalised Lambertian of the optical-wireless
  literature (Kahn and Barry 1997): I = (m + 1) / (2 pi) * P * cos^m(theta), 0 behind.
- :class:`TabulatedPattern`, a measured-style table, linear in angle, normalised exactly.
- The four light fields of the AIRA paper (section "Infrared Light Field Generation"),
  which gives their shapes only: :class:`IrBulbPattern` (concave, single peak over the
  pad) and :class:`VcselPattern` (a donut ring: bimodal in cross section, widened by the
  diffuser lenses). The forms and their parameters are physically motivated guesses
  documented in the class docstrings, not fits to the paper's data.

The bulb's default radiant power, :data:`IR_BULB_RADIANT_POWER_W`, is calibrated from the
paper's 40 m side-facing detection range and the OPT101 + ADC model in photodiode.py.
"""

import dataclasses
import math

import numpy as np

from aira_drake.sensing import photodiode
from aira_drake.scene import schema as scene
from aira_drake.light import spectra


def lambertian_order_from_half_power_angle(phi_half_rad) -> float:
    """Lambertian order m with cos^m(phi_half) = 1/2: m = -ln 2 / ln cos(phi_half)."""
    phi = float(phi_half_rad)
    if not 0.0 < phi < math.pi / 2:
        raise ValueError(f"half-power angle must lie in (0, pi/2) rad, got {phi}")
    return -math.log(2.0) / math.log(math.cos(phi))


class RadiationPattern:
    """Axially symmetric radiant intensity per watt; subclasses define the shape."""

    def intensity_per_watt(self, theta_rad: np.ndarray) -> np.ndarray:
        """Radiant intensity per watt of radiant power [W/sr / W] at angle theta off the
        axis (0..pi), normalised so 2*pi*integral_0^pi I(theta) sin(theta) dtheta = 1."""
        raise NotImplementedError

    def intensity_per_watt_cos(self, cos_theta: np.ndarray) -> np.ndarray:
        """The same, from cos(theta); patterns defined in cos(theta) override this to
        skip the arccos round trip on the light transport's hot path."""
        return self.intensity_per_watt(np.arccos(np.clip(cos_theta, -1.0, 1.0)))


@dataclasses.dataclass(frozen=True)
class LambertianPattern(RadiationPattern):
    """Generalised Lambertian: I / P = (m + 1) / (2 pi) cos^m(theta), 0 for theta > 90 deg.

    m = 1 is the ideal (cosine) Lambertian emitter, m = 0 a uniform hemisphere.
    """

    order: float  # m >= 0, dimensionless

    def __post_init__(self):
        if not self.order >= 0.0:
            raise ValueError(f"Lambertian order must be >= 0, got {self.order}")

    def intensity_per_watt(self, theta_rad):
        return self.intensity_per_watt_cos(np.cos(np.asarray(theta_rad, dtype=float)))

    def intensity_per_watt_cos(self, cos_theta):
        c = np.asarray(cos_theta, dtype=float)
        front = c > 0.0
        c_front = np.where(front, c, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            lobe = np.power(c_front, self.order)
        return np.where(front, (self.order + 1.0) / (2.0 * math.pi) * lobe, 0.0)


class TabulatedPattern(RadiationPattern):
    """A table of relative intensity against the angle off the axis.

    Linear interpolation in angle between the table's points, 0 beyond its last angle.
    The normalisation is exact: on each segment the intensity is a + b*theta and
    integral (a + b theta) sin(theta) dtheta = -a cos(theta) + b (sin(theta) -
    theta cos(theta)).
    """

    def __init__(self, angles_deg, relative_intensity):
        a = np.radians(np.asarray(angles_deg, dtype=float))
        v = np.asarray(relative_intensity, dtype=float)
        if a.ndim != 1 or a.shape != v.shape or a.size < 2:
            raise ValueError("angles_deg and relative_intensity need the same length >= 2")
        if a[0] != 0.0 or a[-1] > math.pi + 1e-12 or np.any(np.diff(a) <= 0.0):
            raise ValueError("angles must start at 0, increase strictly, end <= 180 deg")
        if np.any(v < 0.0) or not np.any(v > 0.0):
            raise ValueError("relative intensities must be >= 0 and not all zero")
        self.angles_rad = a
        self.relative_intensity = v
        slope = np.diff(v) / np.diff(a)
        offset = v[:-1] - slope * a[:-1]

        def antiderivative(t):
            return -offset * np.cos(t) + slope * (np.sin(t) - t * np.cos(t))

        integral = float(np.sum(antiderivative(a[1:]) - antiderivative(a[:-1])))
        self._scale = 1.0 / (2.0 * math.pi * integral)

    def intensity_per_watt(self, theta_rad):
        t = np.asarray(theta_rad, dtype=float)
        return self._scale * np.interp(t, self.angles_rad, self.relative_intensity,
                                       right=0.0)


# ----------------------------------------------------------------------------------
# The AIRA paper's light fields.
# ----------------------------------------------------------------------------------

# Polar angle beyond which the bulb's housing and screw base block all light, deg from
# the bulb axis. An A-shaped LED bulb's housing narrows below its dome, so light leaving
# the dome's rim still passes the housing down to roughly 30 deg below the horizontal;
# a guess, not a measurement (the paper shows only the upper field).
IR_BULB_BASE_CUTOFF_DEG = 120.0


class IrBulbPattern(RadiationPattern):
    """The off-the-shelf IR LED bulb (paper: "IR bulb", light field 4).

    Model: many small surface-mount IR LEDs cover a hemispherical dome, each pointing
    radially outwards with an ideal Lambertian (m = 1, +-60 deg half-power) lobe; the
    bulb's diffusing cap makes the individual lobes broad too. Seen from far away the
    LEDs coincide, and with their normals n spread evenly (per solid angle) over the
    upper hemisphere the intensity in a direction u is proportional to
    integral_hemisphere max(0, n . u) dOmega_n = pi (1 + cos theta) / 2 -- the same
    integral as a tilted plane's view of a uniform sky (Liu and Jordan's isotropic sky).
    So the bulb radiates a cardioid: full on axis, half at the horizontal, which is why
    a side-facing photodiode still sees it from tens of metres.

    Below the horizontal the housing shadows the rim LEDs; the shadow is taken as a
    linear taper in cos(theta) from 1 at 90 deg to 0 at IR_BULB_BASE_CUTOFF_DEG:

        I / P = K (1 + cos theta) / 2 * s(cos theta),
        s = 1 (mu >= 0), 1 - mu / mu_b (mu_b < mu < 0), 0 (mu <= mu_b),
        mu = cos theta, mu_b = cos(IR_BULB_BASE_CUTOFF_DEG),
        1 / K = 2 pi [3/4 - (mu_b / 2 + mu_b^2 / 6) / 2]   (closed-form integral).

    On a plane at height h above the bulb a downward-facing receiver sees
    E = I cos^3(theta) / h^2 ~ (1 + cos theta) cos^3 theta: a single, Gaussian-like
    peak over the bulb, falling monotonically outwards -- the concave field the paper
    measured.
    """

    def __init__(self, base_cutoff_deg: float = IR_BULB_BASE_CUTOFF_DEG):
        if not 90.0 < base_cutoff_deg <= 180.0:
            raise ValueError("base cut-off must lie in (90, 180] deg, "
                             f"got {base_cutoff_deg}")
        self.base_cutoff_deg = base_cutoff_deg
        self._mu_b = math.cos(math.radians(base_cutoff_deg))
        mu_b = self._mu_b
        integral_mu = 0.75 - 0.5 * (mu_b / 2.0 + mu_b**2 / 6.0)
        self._scale = 1.0 / (2.0 * math.pi * integral_mu)

    def intensity_per_watt(self, theta_rad):
        return self.intensity_per_watt_cos(np.cos(np.asarray(theta_rad, dtype=float)))

    def intensity_per_watt_cos(self, cos_theta):
        mu = np.asarray(cos_theta, dtype=float)
        shadow = np.clip(1.0 - np.minimum(mu, 0.0) / self._mu_b, 0.0, 1.0)
        return self._scale * 0.5 * (1.0 + mu) * shadow


# Half angle of the VCSEL's donut ring, deg. Oxide-confined multimode 850 nm VCSELs
# driven hard lase on higher-order (donut) modes with ~15-25 deg full divergence; the
# ring's peak is taken at 10 deg.
VCSEL_RING_HALF_ANGLE_DEG = 10.0
# Diffuser lenses (paper: "VCSEL + lens 1", "VCSEL + lens 2"): angular magnification M
# of the ring, applied to tan(theta), and the blur of the diffusing surface, as the
# angle whose tangent is the 1/e radius of the scatter kernel. Guessed so that the
# rings move out and widen while the centre stays a local minimum (blur < M * ring),
# as the paper describes.
VCSEL_LENS1_MAGNIFICATION = 2.5
VCSEL_LENS1_BLUR_DEG = 8.5
VCSEL_LENS2_MAGNIFICATION = 3.5
VCSEL_LENS2_BLUR_DEG = 16.7


class VcselPattern(RadiationPattern):
    """A VCSEL's donut-mode far field, optionally through a diffuser lens.

    Paper: "VCSEL, no lens" is bimodal in cross section; with lens 1 and lens 2 the
    peaks are "diffused further out" and the pad sits at a local minimum.

    The pattern is written as its footprint on a plane at unit distance,
    F(u) = dP/dA = I(theta) cos^3(theta) with u = tan(theta) (a power density, so the
    optics below conserve power by construction); I = F(tan theta) / cos^3 theta for
    theta < 90 deg and 0 behind (a VCSEL emits from its top surface only).

    - No lens: the first higher-order (LG01, donut) mode of a multimode VCSEL,
      F ~ u^2 exp(-u^2 / s^2), peak at u = s = tan(ring half angle), zero on the axis.
      The fundamental mode is taken as suppressed (spatial hole burning at high drive).
    - Diffuser lens: a negative lens magnifies the ring, s -> s' = M s (paraxially in
      tan theta), and the diffusing surface convolves the footprint with a Gaussian of
      1/e radius b. A donut convolved with a Gaussian stays closed-form:

          F ~ exp(-u^2 / S^2) (A + B u^2),  S^2 = s'^2 + b^2,
          A = b^2 s'^4 / S^4,  B = s'^6 / S^6,

      the ring moves out to u^2 = S^2 (1 - b^2 / s'^2) and the centre fills in to A,
      remaining a local minimum while b < s'.

    Normalisation (closed form): integral F 2 pi u du = pi S^2 (A + B S^2).
    """

    def __init__(self, ring_half_angle_deg: float = VCSEL_RING_HALF_ANGLE_DEG,
                 magnification: float = 1.0, blur_deg: float = 0.0):
        if not 0.0 < ring_half_angle_deg < 90.0 or magnification <= 0.0 \
                or not 0.0 <= blur_deg < 90.0:
            raise ValueError("need 0 < ring angle < 90 deg, magnification > 0, "
                             "0 <= blur < 90 deg")
        s = magnification * math.tan(math.radians(ring_half_angle_deg))
        b = math.tan(math.radians(blur_deg))
        big_s2 = s * s + b * b
        self.ring_half_angle_deg = ring_half_angle_deg
        self.magnification = magnification
        self.blur_deg = blur_deg
        self._width2 = big_s2
        self._a = b * b * s**4 / big_s2**2
        self._b = s**6 / big_s2**3
        self._scale = 1.0 / (math.pi * big_s2 * (self._a + self._b * big_s2))

    def footprint_peak_tan(self) -> float:
        """tan(theta) of the ring's peak on a plane facing the source (F maximal)."""
        return math.sqrt(max(self._width2 - self._a / self._b, 0.0))

    def intensity_per_watt(self, theta_rad):
        t = np.asarray(theta_rad, dtype=float)
        front = t < 0.5 * math.pi
        c = np.where(front, np.cos(t), 1.0)
        u2 = np.where(front, np.tan(t) ** 2, 0.0)
        footprint = np.exp(-u2 / self._width2) * (self._a + self._b * u2)
        return np.where(front, self._scale * footprint / c**3, 0.0)


def paper_pattern(name: str) -> RadiationPattern:
    """The pattern of one of the paper's four light fields (scene.PAPER_SOURCE_NAMES)."""
    if name == "ir_bulb":
        return IrBulbPattern()
    if name == "vcsel_no_lens":
        return VcselPattern()
    if name == "vcsel_lens1":
        return VcselPattern(magnification=VCSEL_LENS1_MAGNIFICATION,
                            blur_deg=VCSEL_LENS1_BLUR_DEG)
    if name == "vcsel_lens2":
        return VcselPattern(magnification=VCSEL_LENS2_MAGNIFICATION,
                            blur_deg=VCSEL_LENS2_BLUR_DEG)
    raise ValueError(f"unknown paper source '{name}'; expected one of "
                     + ", ".join(scene.PAPER_SOURCE_NAMES))


def make_pattern(config) -> RadiationPattern:
    """The pattern for a scene.Lambertian, scene.Tabulated or scene.PaperSource."""
    if isinstance(config, scene.Lambertian):
        if (config.order is None) == (config.half_power_angle_deg is None):
            raise ValueError("give exactly one of order or half_power_angle_deg")
        if config.order is not None:
            return LambertianPattern(float(config.order))
        return LambertianPattern(lambertian_order_from_half_power_angle(
            math.radians(config.half_power_angle_deg)))
    if isinstance(config, scene.Tabulated):
        return TabulatedPattern(config.angles_deg, config.relative_intensity)
    if isinstance(config, scene.PaperSource):
        return paper_pattern(config.name)
    raise TypeError(f"not a pattern configuration: {config!r}")


# ----------------------------------------------------------------------------------
# Emitters.
# ----------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class PointEmitter:
    """A point source at p_WS radiating `pattern` about the unit axis axis_W."""

    name: str
    p_WS: np.ndarray  # (3,) m, source position in world
    axis_W: np.ndarray  # (3,) pattern axis in world, normalised on construction
    radiant_power_w: float  # W, optical power
    pattern: RadiationPattern

    def __post_init__(self):
        p = np.asarray(self.p_WS, dtype=float).reshape(3)
        axis = np.asarray(self.axis_W, dtype=float).reshape(3)
        norm = np.linalg.norm(axis)
        if not norm > 0.0:
            raise ValueError(f"emitter '{self.name}': axis must be non-zero")
        object.__setattr__(self, "p_WS", p)
        object.__setattr__(self, "axis_W", axis / norm)

    def intensity_w_sr(self, directions_W: np.ndarray) -> np.ndarray:
        """W/sr radiated along each direction leaving the source, (..., 3) -> (...).

        The directions are normalised here, so any non-zero length works.
        """
        d = np.asarray(directions_W, dtype=float)
        cos_theta = (d @ self.axis_W) / np.linalg.norm(d, axis=-1)
        return self.radiant_power_w * self.pattern.intensity_per_watt_cos(cos_theta)

    def intensity_w_sr_unit(self, unit_directions_W: np.ndarray) -> np.ndarray:
        """intensity_w_sr for directions already of unit length (the transport's)."""
        return self.radiant_power_w * self.pattern.intensity_per_watt_cos(
            unit_directions_W @ self.axis_W)


def emitter_from_config(config: scene.Emitter) -> PointEmitter:
    """The PointEmitter a scene file's emitter entry describes."""
    return PointEmitter(name=config.name, p_WS=np.asarray(config.position, dtype=float),
                        axis_W=np.asarray(config.direction, dtype=float),
                        radiant_power_w=float(config.radiant_power_w),
                        pattern=make_pattern(config.pattern))


def emitters_from_scene(scene_: scene.Scene) -> list[PointEmitter]:
    """All emitters of a scene, in file order."""
    return [emitter_from_config(e) for e in scene_.emitters]


# ----------------------------------------------------------------------------------
# Calibration of the IR bulb's radiant power.
# ----------------------------------------------------------------------------------

# Paper, "Operating Range": "the side facing PD can still detect the direction of the
# light source up to around 40 meters, where it reaches the limit of the resolution of
# the analog-to-digital converter (ADC)", measured hovering at 1.2 m.
CALIBRATION_GROUND_DISTANCE_M = 40.0  # m, horizontal distance bulb -> photodiode
CALIBRATION_RECEIVER_HEIGHT_M = 1.2  # m above the floor
CALIBRATION_BULB_HEIGHT_M = 0.05  # m, the bulb 5 cm under the pad glass (los_hall.yaml)
CALIBRATION_SIGNAL_LSB = 1.0  # direct signal above the dark output, in ADC LSB


def _ir_bulb_calibrated_power_w() -> float:
    pd = photodiode.Opt101Params()
    adc = photodiode.AdcParams()
    # Irradiance that lifts the OPT101 output by the calibration signal.
    signal_v = CALIBRATION_SIGNAL_LSB * photodiode.lsb_v(adc)
    irradiance = signal_v / (pd.responsivity_a_w * pd.active_area_m2
                             * pd.feedback_resistance_ohm)
    # Side-facing photodiode: normal horizontal, pointing at the bulb in azimuth.
    rise = CALIBRATION_RECEIVER_HEIGHT_M - CALIBRATION_BULB_HEIGHT_M
    distance2 = CALIBRATION_GROUND_DISTANCE_M**2 + rise**2
    cos_psi = CALIBRATION_GROUND_DISTANCE_M / math.sqrt(distance2)
    theta = 0.5 * math.pi - math.atan2(rise, CALIBRATION_GROUND_DISTANCE_M)
    response = float(photodiode.angular_response(cos_psi, pd))
    intensity = irradiance * distance2 / response  # W/sr needed towards the receiver
    in_band_power_w = intensity / float(IrBulbPattern().intensity_per_watt(theta))
    # The photodiodes look through the default filter stack, which passes a fraction
    # spectra.ir_bulb_default_stack_weight() = 0.670 of what a bare OPT101 at 0.55 A/W
    # would read of the bulb: the bulb must radiate that much more.
    return in_band_power_w / spectra.ir_bulb_default_stack_weight()


IR_BULB_RADIANT_POWER_W: float = _ir_bulb_calibrated_power_w()
"""W, radiant power of the IR bulb, calibrated to the paper's 40 m detection range.

Chosen so that the *direct* light of the bulb lifts a side-facing OPT101 (tilt 0,
normal horizontal, pointing at the bulb; default Opt101Params: 0.55 A/W at ~850 nm,
5.2 mm^2, 1 MOhm) behind the default filter stack (spectra.DEFAULT_FILTER_STACK)
read by the 16-bit +-4.096 V ADC (1 LSB = 8.192 V / 2^16 = 125 uV)
by exactly CALIBRATION_SIGNAL_LSB = 1 LSB above its dark output at
CALIBRATION_GROUND_DISTANCE_M = 40 m ground distance, the photodiode
CALIBRATION_RECEIVER_HEIGHT_M = 1.2 m and the bulb CALIBRATION_BULB_HEIGHT_M = 0.05 m
above the floor:

    E = 1 LSB / (R A R_f) = 125 uV / 2.86 V/(W/m^2) = 4.4e-5 W/m^2,
    d = sqrt(40^2 + 1.15^2) m, psi = 1.65 deg, theta = 88.35 deg off the bulb axis,
    P_in_band = E d^2 / cos(psi) / (I(theta) / P)  ~= 0.73 W,
    P = P_in_band / w_bulb = 0.7305 W / 0.670 ~= 1.09 W,

w_bulb the bulb's spectral weight through the default filters (spectra.spectral_weight:
the stack's transmission times the OPT101's relative responsivity, averaged over the
bulb's spectrum). Before spectra existed the model had no filters and the bulb was
0.73 W; its signal at every point is the same now (to the 0.1 % of rounding 1.0897 W
to 1.09 W in the scene files).

Reflections are left out, on purpose (revisited for issue 11, docs/light.md "Bulb
power"): the paper does not say where it measured the 40 m, over open ground they add
0.4 % there, and in a corridor or a large hall they would add about a quarter to the
yaw-sweep contrast (a bulb of about 0.87 W). This is the open-field value. The pad glass does not enter: the ray leaves the bulb sideways,
below the glass. The value scales as 1 / responsivity, whose reading off the datasheet
curve is the largest uncertainty here. Scene files round it (los_hall.yaml, and the
scene.Emitter default).
"""
