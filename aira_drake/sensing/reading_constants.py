"""What a photodiode reading means to whoever reads it: the constants of the OPT101 + ADC.

The guidance law, its jump detector and the reading filter interpret readings against
the sensor's dark output, its noise, the ADC step and the level where the OPT101
saturates. They get them from here, derived from the scenario's Opt101Params and
AdcParams (aira_drake/sensing/photodiode.py) where the Diagram is built, so a changed
photodiode or ADC changes what they assume.
"""

import dataclasses
import math

from aira_drake.sensing.photodiode import (AdcParams, Opt101Params, lsb_v, reading_noise_rms_v,
                                          saturation_voltage)

# V, a reading within this of the OPT101's output swing counts as saturated. Assumption:
# a saturated photodiode reads the swing (3.7 V at a 5 V supply), but the calibration's
# gain correction (aira_drake/sensing/pd_mismatch.py, gains spread by 3 %) moves it by
# up to ~0.1 V, so the threshold sits that far below; 3.7 - 0.1 = 3.6 V is the value
# the guidance used before it was derived.
SATURATION_MARGIN_V = 0.1


@dataclasses.dataclass(frozen=True)
class ReadingConstants:
    """One reading's constants (V), the same for every photodiode of a board."""

    dark_v: float  # V, output with no light (Opt101Params.dark_output_v)
    # V rms, noise of one reading in the dark before quantisation, at the ADC's data rate:
    # the OPT101's dark noise averaged over one conversion and the ADC's own noise in
    # quadrature (photodiode.reading_noise_rms_v at zero light; 37 uV at 250 SPS and
    # +-4.096 V, against the 300 uV the OPT101 shows over its 0.1 Hz - 20 kHz band).
    noise_rms_v: float
    lsb_v: float  # V, one ADC step (photodiode.lsb_v)
    # V, readings at or above this count as saturated: the OPT101's swing
    # (photodiode.saturation_voltage) less SATURATION_MARGIN_V.
    saturation_v: float
    # s, how old the light in a reading is when the guidance gets it: one ADC sample
    # period, plus the reading filter's delay_samples; set where the Diagram is built
    # (systems/diagram.py, reading_latency_s). The drone's designer knows the chain, so
    # the law may use it: a yaw sweep at 90 deg/s turns 1.8 deg in 20 ms.
    latency_s: float = 0.0

    @property
    def reading_noise_v(self) -> float:
        """V rms, error of one reading at low light (51 uV at the defaults): noise_rms_v
        and the ADC's rounding (uniform over one step, LSB / sqrt(12)) in quadrature.
        The rounding term holds for a light level that moves across codes between
        readings; a steady level with noise_rms_v below one LSB mostly repeats its code,
        a fixed error of up to LSB / 2 rather than noise. Shot noise is left out: it
        matters only at strong light."""
        return math.hypot(self.noise_rms_v, self.lsb_v / math.sqrt(12.0))


def reading_constants(opt101: Opt101Params, adc: AdcParams) -> ReadingConstants:
    """The constants of a reading of `opt101` through `adc`."""
    return ReadingConstants(
        dark_v=opt101.dark_output_v,
        noise_rms_v=float(reading_noise_rms_v(0.0, opt101, adc)), lsb_v=lsb_v(adc),
        saturation_v=saturation_voltage(opt101) - SATURATION_MARGIN_V)
