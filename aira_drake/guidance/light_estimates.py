"""Estimates of the light from photodiode readings: pure numpy, no state.

What the guidance law (aira_drake/guidance/photodiode_law.py) reads off the photodiodes (PD):

- sweeps: ``fit_yaw_sweep`` (the light's azimuth from a PD turned through 360 deg, a
  virtual ArPD), ``fit_yaw_lobe`` (the same from the readings near the peak alone,
  blind to light from behind), ``sweep_background_v`` (the level facing away from the
  light), ``fit_tilt_sweep`` (the servo tilt that aims the PD at the light);
- the approach: ``window_slope`` (d(level)/dt over a short window), ``tilt_rate_rad_s``
  (the tilt rate that keeps a PD aimed while the irradiance grows),
  ``best_tilt_from_ratio`` (the aim from the downward / motorized ratio);
- the array: ``arpd_direction_H`` (the paper's ArPD vector), ``arpd_gradient_H``
  (least-squares gradient over the PD positions), ``relative_spread`` (how equal the
  readings are);

Frames: body B (x forward, y left, z up, origin at the CoM); heading frame H
(yaw-aligned, z up). PD positions are used in H as if B were level. Readings are V,
OPT101 outputs (dark offset included unless a function says otherwise).
"""

import dataclasses
import math

import numpy as np

from aira_drake.guidance.rigs import Rig

HALF_PI = 0.5 * math.pi


@dataclasses.dataclass(frozen=True)
class SweepFit:
    """c + a cos(x - angle) fitted to a sweep."""

    angle_rad: float  # rad, where the fitted sinusoid peaks
    amplitude_v: float  # V, a >= 0; 2a is the directional contrast
    offset_v: float  # V, c (dark and ambient included)


def _azimuth_bins(azimuth_rad, n_bins: int):
    """(azimuths wrapped to [0, 2 pi), each sample's bin index, samples per bin)."""
    az = np.mod(np.asarray(azimuth_rad, float), 2.0 * math.pi)
    bins = np.minimum((az / (2.0 * math.pi) * n_bins).astype(int), n_bins - 1)
    return az, bins, np.bincount(bins, minlength=n_bins)


def fit_yaw_sweep(azimuth_rad, values_v, n_bins: int = 36) -> SweepFit:
    """Least-squares c + a cos(az - angle) over a yaw sweep, every azimuth bin weighted
    equally (so a sweep that lingers somewhere does not bias it).

    For any lobe symmetric about the light's azimuth the fitted angle is that azimuth;
    it is the sweep's first Fourier harmonic, i.e. the ArPD vector sum of the virtual
    array the turning PD traces.
    """
    az, bins, counts = _azimuth_bins(azimuth_rad, n_bins)
    v = np.asarray(values_v, float)
    if az.size < 3:
        return SweepFit(0.0, 0.0, float(v.mean()) if v.size else 0.0)
    sw = 1.0 / np.sqrt(counts[bins])
    A = np.column_stack([np.ones_like(az), np.cos(az), np.sin(az)])
    (c, ca, sa), *_ = np.linalg.lstsq(A * sw[:, None], v * sw, rcond=None)
    return SweepFit(math.atan2(sa, ca), math.hypot(ca, sa), float(c))


@dataclasses.dataclass(frozen=True)
class LobeFit:
    """The light's azimuth from the readings near a yaw sweep's peak alone."""

    angle_rad: float  # rad, the lobe's axis
    error_rad: float  # rad, its standard error under white reading noise (pi: no fit)


def fit_yaw_lobe(azimuth_rad, values_v, noise_rms_v: float, n_bins: int = 36,
                 half_width_rad: float = math.radians(60.0), iterations: int = 3) -> LobeFit:
    """c + a cos(az - angle) fitted only within half_width_rad of the lobe's axis
    (found by iterating from the highest azimuth bin), every bin weighted equally.

    A side-facing cosine PD reads a light at azimuth psi as a half-cosine lobe,
    max(cos(az - psi), 0): within +-60 deg of the direct lobe's axis the direct light is
    exactly the fitted cosine, and light arriving from more than 150 deg away from it
    (lit surfaces behind the drone) adds nothing to those readings. The whole turn's
    first harmonic (fit_yaw_sweep) counts that light too and is pulled towards it:
    beyond an opening, by 4-10 deg towards the bright room behind the drone (env2,
    env4, env5). The price is noise: a third of the samples and a narrower lever arm, against the lobe's full
    height where the whole turn's harmonic has half of it, give an error 1.13 times the
    whole turn's for a lone lobe, so the law uses it only where the whole turn is
    pulled off it by more than that noise (yaw_search._sweep_heading).
    """
    az, bins, counts = _azimuth_bins(azimuth_rad, n_bins)
    v = np.asarray(values_v, float)
    if az.size < 3:
        return LobeFit(0.0, math.pi)
    sums = np.bincount(bins, weights=v, minlength=n_bins)
    seen = counts > 0
    means = np.where(seen, sums / np.maximum(counts, 1), -np.inf)
    angle = (int(np.argmax(means)) + 0.5) * 2.0 * math.pi / n_bins
    weight = 1.0 / counts[bins]  # each bin's samples together weigh as one sample
    error = math.pi
    for _ in range(iterations):
        d = np.angle(np.exp(1j * (az - angle)))
        near = np.abs(d) <= half_width_rad
        if np.count_nonzero(seen[np.unique(bins[near])]) < 4:
            return LobeFit(angle, math.pi)
        A = np.column_stack([np.ones(near.sum()), np.cos(d[near]), np.sin(d[near])])
        w = weight[near]
        normal = A.T @ (A * w[:, None])
        (c, a, b) = np.linalg.solve(normal, A.T @ (w * v[near]))
        if a <= 0.0:  # no peak within the window
            return LobeFit(angle, math.pi)
        # Weighted least squares with white noise: cov = N^-1 (A^T W^2 A) N^-1 sigma^2.
        inverse = np.linalg.inv(normal)
        cov = inverse @ (A.T @ (A * (w * w)[:, None])) @ inverse * noise_rms_v**2
        angle = angle + math.atan2(b, a)
        error = min(math.sqrt(max(cov[2, 2], 0.0)) / a, math.pi)
    return LobeFit(float(np.mod(angle, 2.0 * math.pi)), float(error))


def sweep_direction_error_rad(fit: SweepFit, n_samples: int, noise_rms_v: float) -> float:
    """rad, standard error of a yaw sweep's fitted angle under white reading noise.

    For n samples spread evenly over the turn, the least-squares cosine and sine
    coefficients each have variance 2 sigma^2 / n, so the angle's error across the
    fitted amplitude a is sigma sqrt(2 / n) / a (small-error limit; capped at pi).
    """
    if n_samples < 3 or fit.amplitude_v <= 0.0:
        return math.pi
    return min(noise_rms_v * math.sqrt(2.0 / n_samples) / fit.amplitude_v, math.pi)


def sweep_background_v(azimuth_rad, values_v, n_bins: int = 36,
                       quantile: float = 0.25) -> float:
    """V, the level of a side-facing yaw sweep where it faces away from the light.

    A side-facing (tilt 0) PD turned away from a light below the horizon has it behind
    its plane (cos psi < 0) for half the turn, so that half reads only dark, ambient and
    diffuse light. The lower quartile of the azimuth-bin means lies in that half and,
    unlike the minimum, is not pulled down by the noise.
    """
    _, bins, counts = _azimuth_bins(azimuth_rad, n_bins)
    v = np.asarray(values_v, float)
    sums = np.bincount(bins, weights=v, minlength=n_bins)
    means = sums[counts > 0] / counts[counts > 0]
    return float(np.quantile(means, quantile))


def fit_tilt_sweep(tilt_rad, values_v, near_rad: float = math.radians(10.0)
                   ) -> tuple[float, float]:
    """(tilt of the maximum in [0, pi/2] rad, mean reading V within `near_rad` of it).

    A cosine PD aimed off the light by psi reads ~cos(psi); in the vertical plane
    towards the light psi = tilt - tilt*, so c + a cos(tilt) + b sin(tilt) fits the
    sweep exactly and tilt* = atan2(b, a), using every sample instead of the noisy
    argmax. Without a maximum in the range, the argmax of the samples is used. The
    reading is a plain mean of the samples near the maximum: unlike the fitted peak it
    has a known noise (rms / sqrt(count)), which the detection test relies on.
    """
    x = np.asarray(tilt_rad, float)
    v = np.asarray(values_v, float)
    if x.size == 0:
        return 0.0, 0.0
    best = None
    if np.ptp(x) >= near_rad:
        A = np.column_stack([np.ones_like(x), np.cos(x), np.sin(x)])
        (_, a, b), *_ = np.linalg.lstsq(A, v, rcond=None)
        if a > 0.0 or b > 0.0:
            best = float(np.clip(math.atan2(b, a), 0.0, HALF_PI))
    if best is None:
        best = float(np.clip(x[int(np.argmax(v))], 0.0, HALF_PI))
    near = np.abs(x - best) <= near_rad
    return best, float(v[near].mean()) if np.any(near) else float(v.max())


def window_slope(t_s, values) -> tuple[float, float]:
    """(least-squares slope per s, mean) of a short series."""
    t = np.asarray(t_s, float)
    v = np.asarray(values, float)
    if t.size < 3 or np.ptp(t) <= 0.0:
        return 0.0, float(v.mean()) if v.size else 0.0
    tc = t - t.mean()
    return float(np.dot(tc, v - v.mean()) / np.dot(tc, tc)), float(v.mean())


def tilt_rate_rad_s(tilt_rad: float, dlnE_dt_1_s: float, exponent: float = 2.0) -> float:
    """d(tilt)/dt that keeps a PD aimed at a point source while E ~ 1/d^n grows.

    Derivation: the best tilt is tilt = atan(h / r) for a height h above the light and a
    ground distance r, d^2 = h^2 + r^2. At constant h, d(tilt)/dt = -h r'/d^2, and
    d' = r r'/d, so d(tilt)/dt = -(h/r) d'/d = -tan(tilt) d'/d. With E ~ d^-n,
    d(ln E)/dt = -n d'/d, hence d(tilt)/dt = tan(tilt)/n * d(ln E)/dt
    (n = 2: the brief's 0.5 tan(tilt) d(ln E)/dt).
    """
    return math.tan(tilt_rad) * dlnE_dt_1_s / exponent


def best_tilt_from_ratio(ratio: float, tilt_rad: float) -> float:
    """Best tilt (rad) from ratio = downward reading / motorized reading (dark removed).

    For cosine PDs and a point source at elevation e below the horizon, straight ahead,
    a downward PD reads I sin(e) / d^2 and the motorized PD at tilt tau reads
    I cos(tau - e) / d^2. Their ratio rho = sin(e) / cos(tau - e) gives
    tan(e) = rho cos(tau) / (1 - rho sin(tau)), and the best tilt is e.
    """
    denominator = 1.0 - ratio * math.sin(tilt_rad)
    if denominator <= 0.0:
        return HALF_PI
    return float(np.clip(math.atan2(ratio * math.cos(tilt_rad), denominator), 0.0, HALF_PI))


def _array_offsets_H(rig: Rig, indices) -> np.ndarray:
    """(k, 2) m, horizontal PD positions relative to the centroid of `indices`."""
    p = np.array([rig.mounts[i].p_BP[:2] for i in indices], float)
    return p - p.mean(axis=0)


def arpd_direction_H(rig: Rig, readings_v, dark_v: float) -> np.ndarray:
    """(3,) sum_i (reading_i - dark) r_i, r_i the horizontal PD positions in H.

    The paper's ArPD vector ("treat the location of each PD as vectors ... scale each
    vector [by the intensity] before summing"). r_i are taken about the PDs' centroid,
    which is the CoM for every make_rig rig, so the dark level (and any ambient DC)
    cancels and the vector is proportional to the intensity gradient.
    """
    v = np.asarray(readings_v, float)
    r = _array_offsets_H(rig, range(len(rig.mounts)))
    out = np.zeros(3)
    out[:2] = (v - dark_v) @ r
    return out


def arpd_gradient_H(rig: Rig, readings_v, indices=None) -> np.ndarray:
    """(2,) V/m, least-squares gradient of the readings over the PD positions in H.

    For N >= 3 PDs evenly on a circle of radius R it is 2 / (N R^2) times
    arpd_direction_H. Two PDs only see the gradient along the line joining them.
    """
    idx = tuple(range(len(rig.mounts))) if indices is None else tuple(indices)
    v = np.asarray(readings_v, float)[list(idx)]
    r = _array_offsets_H(rig, idx)
    grad, *_ = np.linalg.lstsq(r, v - v.mean(), rcond=None)
    return grad


def relative_spread(values_v, dark_v: float) -> float:
    """(max - min) / (mean - dark) of array readings; inf without light."""
    v = np.asarray(values_v, float)
    level = float(v.mean()) - dark_v
    if level <= 0.0:
        return math.inf
    return float(v.max() - v.min()) / level
