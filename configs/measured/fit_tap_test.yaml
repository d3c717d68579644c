# The synthetic tap test of ../tap_test.csv (the two_direction_modes tool point turned by 5°,
# with 1% noise, 6 digits) with a fitted modal model (vector fitting, Gustavsen & Semlyen
# (1999)): `lobes sweep` runs SDM on measured data, `lobes verify` simulates it. The fit
# error per term is printed (about 1.5%: the noise) and written to run.json; a fit that
# misses the data by more than the tolerance near the dominant modes is refused.
name: two-direction end mill, fitted tap test
structure:
  frf_file: ../tap_test.csv
  fit: {modes: auto, tolerance: 0.1}
cutting:
  teeth: 3
  kt_n_per_mm2: 796
  kr: 0.212
  radial_immersion: 0.5
  milling: down
sweep:
  method: sdm
  spindle_speed_rpm: {min: 4000, max: 30000, points: 40}
  depth_max_mm: 20
output:
  dir: out/measured_fit_tap_test
