# Open ground in daylight: the landing station on flat ground with no walls, under a
# heavily overcast sky (the paper's "Outdoors" paragraph, section "Landing Station and
# Light Field Generation"). Daylight model: aira_drake/light/daylight.py (isotropic sky,
# Lambertian ground); its spectrum is the sun's (5778 K blackbody).
#
# Why overcast and not full sun: with the OPT101's 1 MOhm gain (fixed by the bulb's
# 40 m range calibration), daylight through the default 850 nm filter stack counts with
# spectral weight 0.0305 (aira_drake.light.spectra), so the filtered photodiode saturates
# (1.29 W/m^2 effective, 3.7 V) once a side-facing photodiode sees more than ~70 W/m^2
# of diffuse sky. Full sun (900 W/m^2 beam at 60 deg elevation plus 100 W/m^2 sky)
# saturates it by a factor of 4 even filtered, and by ~65 without filters
# (tests/scenarios/test_outdoor.py computes both). The sky below, 40 W/m^2 diffuse (a dull
# overcast day, roughly 4 to 5 klux), is inside the range where the paper's finding
# (filtered: a DC offset; unfiltered: saturation) can hold.
description: >
  Open ground, no enclosure, heavy overcast: 40 W/m^2 diffuse sky, ground albedo 0.2.
  Landing station (20 x 25 cm glass, 10 cm above the ground) at the origin with the
  IR bulb 5 cm beneath the glass.
station:
  position: [0.0, 0.0, 0.10]
  pad_size: [0.20, 0.25]
  glass_transmittance: 0.98
emitters:
  - name: ir_bulb
    position: [0.0, 0.0, 0.05]
    direction: [0.0, 0.0, 1.0]
    radiant_power_w: 1.09  # W, emitters.IR_BULB_RADIANT_POWER_W rounded
    pattern: !PaperSource {name: ir_bulb}
    spectrum: !IrBulbSpectrum {}
ambient:
  sun_irradiance_w_m2: 0.0  # overcast: no beam
  sky_irradiance_w_m2: 40.0  # W/m^2 on the horizontal
  ground_albedo: 0.2  # bare soil / weathered concrete, broadband
starts:
  three_m: [3.0, 0.0, 1.1]
  six_m: [0.0, 6.0, 1.0]
