# The default hall (scenes/los_hall.yaml) with a high-powered incandescent lamp next to
# the landing station: the paper's "External Light Sources" experiment (section
# "Landing Station and Light Field Generation": "We set a high powered lamp next to the
# IR light bulb and measure the light field at 1.1 m above the ground").
#
# The lamp: a 100 W (electrical) gas-filled tungsten household lamp with its shade
# removed (the worst case: nothing screens its light), its filament at 2800 K (100 W
# general-service lamps run at 2800-2850 K). Radiant power 80 W: a gas-filled
# incandescent lamp radiates ~80 % of its input (visible ~10 %, infrared ~70 %; the
# rest leaves by conduction and convection through the fill gas); the glass envelope
# absorbs and re-emits the far infrared beyond ~3 um, which silicon does not see
# anyway. A bare A-shaped bulb radiates nearly uniformly except towards its screw base:
# uniform to 135 deg from the up axis, tapering to nothing at 180 deg. It stands 0.8 m
# from the pad (on a 0.5 m stool), perpendicular to the default approach from +x.
#
# What the spectra give (aira_drake/light/spectra.py, tests/scenarios/test_lamp.py): per watt, the
# lamp's in-band signal is 23 % of the bulb's on a bare OPT101 and 3.5 % behind the
# default 850 nm + 780 nm stack, a 6.6x rejection. 80 W of lamp is still 1.9 W of
# bulb-equivalent light behind the filters, against the bulb's 0.73 W: the filtered
# lamp still out-shines the bulb at 1.1 m over the pad (up to 1.6x within 0.25 m
# of the pad centre; 10x without filters). For the lamp to change the filtered
# field there by at most 10 %, it could radiate at most ~5 W from this spot.
description: >
  Indoor hall, 30 x 30 x 3 m (as los_hall), landing station at the origin with the IR
  bulb, and a bare 100 W incandescent lamp (80 W radiant, 2800 K) 0.8 m from the pad
  at 0.5 m height.
room:
  min: [-15.0, -15.0, 0.0]
  max: [15.0, 15.0, 3.0]
  reflectance: {floor: 0.3, ceiling: 0.8, walls: 0.6}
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
  - name: lamp
    position: [0.0, 0.8, 0.5]
    direction: [0.0, 0.0, 1.0]  # base down
    radiant_power_w: 80.0  # W, 0.8 x 100 W electrical (see above)
    pattern: !Tabulated {angles_deg: [0, 135, 180], relative_intensity: [1, 1, 0]}
    spectrum: !Blackbody {temperature_k: 2800}
starts:
  three_m: [3.0, 0.0, 1.1]  # approach from +x: the drone meets the pad before the lamp
  lamp_side: [-2.0, 2.0, 1.0]  # approach over the lamp
