"""Daylight on open ground at a photodiode, as plain numpy.

Model (the isotropic-sky model of Liu and Jordan 1963, the one photovoltaics uses for
tilted panels): a receiver with unit normal n (n_z its world-up component) above an
infinite, flat, Lambertian ground sees

    E = E_beam max(0, n . s)                      sun beam, s the unit sun direction
      + E_sky (1 + n_z) / 2                       isotropic sky, E_sky on a horizontal
      + rho (E_beam sin(elevation) + E_sky) (1 - n_z) / 2     the lit ground

(the sky and the ground each fill a hemisphere bounded by the horizontal through the
receiver; a cosine receiver sees a uniform hemisphere of radiance L tilted by beta with
pi L (1 + cos beta) / 2). Light enters the photodiode through its filters as the sun's
spectrum (a blackbody at spectra.SUN_TEMPERATURE_K; an overcast sky is white, so the
sky takes the same spectrum; a clear blue sky is bluer, which makes the sky's in-band
part an overestimate). The result is effective irradiance (spectra.spectral_weight).

Assumptions, documented: the receiver is a cosine detector with the full 90 deg field
of view (a narrower FOV or a tabulated angular response is not applied to daylight);
nothing shades the beam or the ground (open ground, the drone's own shadow ignored);
the ground's reflectance is flat over the filter band.
"""

import math

import numpy as np

from aira_drake.light import spectra


def sun_direction_W(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit vector towards the sun; azimuth from world +x towards +y."""
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az),
                     math.sin(el)])


class Daylight:
    """Effective daylight irradiance on photodiodes for one scene.Ambient and stack."""

    def __init__(self, ambient, filters):
        self.ambient = ambient
        self.s_W = sun_direction_W(ambient.sun_elevation_deg, ambient.sun_azimuth_deg)
        # Daylight's in-band weight through the scenario's filters.
        self.spectral_weight = float(spectra.spectral_weight(
            spectra.blackbody_fraction_per_nm(spectra.SUN_TEMPERATURE_K), filters))
        beam, sky = ambient.sun_irradiance_w_m2, ambient.sky_irradiance_w_m2
        self.ground_irradiance_w_m2 = beam * self.s_W[2] + sky  # W/m^2, on the ground

    def irradiance_w_m2(self, normals_W) -> np.ndarray:
        """(N,) W/m^2 of daylight (all wavelengths) on cosine receivers facing
        normals_W (N, 3), any non-zero length."""
        n = np.asarray(normals_W, float).reshape(-1, 3)
        n = n / np.linalg.norm(n, axis=1)[:, None]
        a = self.ambient
        beam = a.sun_irradiance_w_m2 * np.maximum(n @ self.s_W, 0.0)
        sky = a.sky_irradiance_w_m2 * 0.5 * (1.0 + n[:, 2])
        ground = a.ground_albedo * self.ground_irradiance_w_m2 * 0.5 * (1.0 - n[:, 2])
        return beam + sky + ground

    def effective_irradiance(self, normals_W) -> np.ndarray:
        """(N,) W/m^2 effective irradiance (the bulb-calibrated units the photodiode
        model reads): irradiance_w_m2 times the daylight's spectral weight."""
        return self.spectral_weight * self.irradiance_w_m2(normals_W)
