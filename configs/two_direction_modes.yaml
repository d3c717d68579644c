# A two-direction, multi-mode tool point: an end mill in a stiff spindle, the numbers typical
# of a 12 mm carbide end mill with 40 mm stick-out in a 40-taper holder (illustrative, not a
# measured machine). x = feed, y = normal, per the README; no cross terms.
# Cutting data: aluminium 7075 with a 3-flute cutter, Kt = 796 N/mm², Kr = 0.212
# (Altintas, "Manufacturing Automation", 2nd ed., Table 2.1 style values, rounded).
# The same tool point as a "measured" FRF is in two_direction_frf.yaml / tap_test.csv.
name: two-direction end mill, half immersion
structure:
  modes:
    x:
      - {frequency_hz: 610, damping_ratio: 0.035, stiffness_n_per_m: 3.2e7}
      - {frequency_hz: 1420, damping_ratio: 0.018, stiffness_n_per_m: 1.1e7}
    y:
      - {frequency_hz: 650, damping_ratio: 0.030, stiffness_n_per_m: 3.6e7}
      - {frequency_hz: 1510, damping_ratio: 0.020, stiffness_n_per_m: 1.3e7}
cutting:
  teeth: 3
  kt_n_per_mm2: 796
  kr: 0.212
  radial_immersion: 0.5
  milling: down
sweep:
  method: zoa
  spindle_speed_rpm: {min: 4000, max: 30000, points: 2000}
  chatter_freq_hz: {min: 300, max: 3000, points: 20000}
  lobes: 40
output:
  dir: out/two_direction_modes
