"""One photodiode's reading at a point of a scene, for a scenario: the library half of
``scripts/irradiance.py --photodiode``.

The light takes the flights' path (sensing.receiver.Receiver: each emitter's spectral
weight through the scenario's filters and its angular response; the reflections' fast
path, or the reference gather), then the OPT101 and the ADC of the scenario
(sensing.photodiode): the mean output, its noise at the ADC's data rate, and the code
the ADC reads for the mean.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from aira_drake.light import emitters as emitters_mod
from aira_drake.light.daylight import Daylight
from aira_drake.light.light_field import DIRECT_ONLY, REFLECTION_METHODS
from aira_drake.sensing import photodiode
from aira_drake.sensing.receiver import Receiver
from aira_drake.scene.geometry import SceneGeometry


def point_reading(scenario, scene, p_W, n_W, *, method: str = "fast", cache_dir=None,
                  data_rate_sps: float | None = None
                  ) -> dict:
    """A photodiode of `scenario` (its photodiode, ADC, filters, receiver switches and
    reflection_bounces) at p_W facing n_W in `scene`, every emitter at nominal power.

    Returns a JSON-ready dict: the effective irradiance terms in W/m^2 ("direct_w_m2",
    "reflected_w_m2" per bounce order, "daylight_w_m2", "effective_irradiance_w_m2"),
    "signal_v" (the mean output above the dark level, V), "output_v" (the mean output,
    clipped at saturation), "noise_v_rms" (one reading's noise at the data rate, before
    quantisation), "reading_v" (the ADC code of the mean output, in V), "lsb_v",
    "data_rate_sps", "bounces" and "method". data_rate_sps overrides the scenario's
    ADC rate (validated like the scenario's).
    """
    from aira_drake.light.scene_reflections import scene_reflections
    from aira_drake.sensing.adc import validate_adc

    if method not in REFLECTION_METHODS:
        raise ValueError(f"method must be one of {REFLECTION_METHODS}, got {method!r}")
    adc = scenario.adc if data_rate_sps is None else dataclasses.replace(
        scenario.adc, data_rate_sps=data_rate_sps)
    validate_adc(adc)
    geometry = SceneGeometry.from_scene(scene)
    sources = emitters_mod.emitters_from_scene(scene)
    receiver = Receiver.for_scenario(scenario, scene)
    p = np.asarray(p_W, float).reshape(1, 3)
    n = np.asarray(n_W, float).reshape(1, 3)
    n = n / np.linalg.norm(n)
    direct = float(receiver.effective_irradiance(geometry, sources, p, n)[0])
    reflected: list[float] = []
    bounces = scenario.reflection_bounces
    model = scene_reflections(geometry, sources, bounces, cache_dir=cache_dir)
    if model is not None:
        gather = (model.reflected_irradiance if method == "fast"
                  else model.reflected_irradiance_reference)
        reflected = [float(e) for e in gather(
            p, n, fov_deg=receiver.params.fov_deg, angular_response=receiver.responses,
            emitter_power_scale=receiver.spectral_weights)[:, 0]]
    daylight = 0.0 if scene.ambient is None else float(
        Daylight.for_scenario(scene.ambient, scenario).effective_irradiance(n)[0])
    total = direct + sum(reflected) + daylight
    opt101 = scenario.photodiode
    output = float(np.clip(photodiode.mean_output_voltage(total, opt101), 0.0,
                           photodiode.saturation_voltage(opt101)))
    return {
        "direct_w_m2": direct, "reflected_w_m2": reflected, "daylight_w_m2": daylight,
        "effective_irradiance_w_m2": total,
        "signal_v": output - opt101.dark_output_v, "output_v": output,
        "noise_v_rms": float(photodiode.reading_noise_rms_v(total, opt101, adc)),
        "reading_v": float(photodiode.counts_to_volts(photodiode.quantize(output, adc),
                                                      adc)),
        "lsb_v": photodiode.lsb_v(adc), "data_rate_sps": float(adc.data_rate_sps),
        "bounces": int(bounces), "method": method if bounces > 0 else DIRECT_ONLY}
