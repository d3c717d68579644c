# The tool point of two_direction_modes.yaml as a measured FRF: tap_test.csv is a synthetic
# tap test made by make_tap_test.py from those modes, with the principal axes turned by 5°
# (so cross FRFs xy, yx are present) and 1% noise. Columns per the README, m/N.
# Chatter frequencies default to the measured range (200–3200 Hz); asking for frequencies
# outside it is an error.
name: two-direction end mill, tap-test FRF
structure:
  frf_file: tap_test.csv
cutting:
  teeth: 3
  kt_n_per_mm2: 796
  kr: 0.212
  radial_immersion: 0.5
  milling: down
sweep:
  method: zoa
  spindle_speed_rpm: {min: 4000, max: 30000, points: 2000}
  lobes: 40
output:
  dir: out/two_direction_frf
