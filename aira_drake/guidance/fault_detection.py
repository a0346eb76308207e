"""What the guidance can tell, from its own inputs, about a sensor gone wrong.

Pure functions on readings (V) and servo angles (rad). The guidance law
(aira_drake.guidance.recovery) stops and hovers while one of them fires ("hold"),
searches again once it clears, and aborts when it does not clear in time.
"""

import numpy as np


def track_words(word_v, since_s, readings_v, t_s: float, lsb_v: float):
    """(word_v, since_s) after a sample: each photodiode's reading when it last changed
    by half an ADC step or more, and the time it did. Pass empty arrays at the start."""
    v = np.asarray(readings_v, float)
    word_v = np.asarray(word_v, float)
    if word_v.shape != v.shape:
        return v.copy(), np.full(v.shape, float(t_s))
    changed = np.abs(v - word_v) >= 0.5 * lsb_v
    return np.where(changed, v, word_v), np.where(changed, float(t_s), since_s)


def stuck_photodiodes(since_s, t_s: float, readings_v, window_s: float, lsb_v: float,
                      noise_rms_v: float, saturation_v: float) -> np.ndarray:
    """(N,) bool: photodiodes whose reading has not changed by a single ADC step for
    window_s (since_s from track_words).

    A live OPT101 read by the ADC dithers by its dark noise (300 uV rms = 2.4 LSB of
    the ADS1115), so T equal words in a row (T >= 12) have a probability below 1e-10;
    only an acquisition that returns a stale word does that. Not decidable, so never
    reported, when the noise is below one LSB (a coarse ADC reads constant words) or at
    saturation (a saturated output is constant too).
    """
    v = np.asarray(readings_v, float)
    if noise_rms_v < lsb_v:
        return np.zeros(v.shape, bool)
    return (float(t_s) - np.asarray(since_s, float) >= window_s) & (v < saturation_v)


def inconsistent_array(levels_v: np.ndarray, floor_v: float, ratio: float) -> bool:
    """Whether downward photodiodes a few cm apart disagree beyond what light can do:
    one reads nothing (below the noise floor, above background) while another reads
    more than `ratio` times the floor. Their irradiances differ by a few tens of
    percent at most (the array spans 4-8 cm at >= 0.1 m height), so one of them is
    dead or blocked."""
    levels = np.asarray(levels_v, float)
    if levels.size < 2:
        return False
    return bool(levels.min() < floor_v and levels.max() >= ratio * floor_v)


def servo_lagging(commanded_rad: float, measured_rad: float, tolerance_rad: float) -> bool:
    """Whether the servo is away from the angle it was last commanded to."""
    return bool(np.isfinite(commanded_rad) and abs(commanded_rad - measured_rad) > tolerance_rad)
