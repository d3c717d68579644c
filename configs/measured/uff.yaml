# The tool point of two_direction_modes.yaml with its axes turned by 5° (cross terms xy = yx),
# noise-free, 200–3200 Hz; written by configs/make_measured_examples.py. Every measured_*
# config here gives the same boundary (tests/test_measured_formats.py).
# As UFF 58 (ASCII, single precision: the E13.5 fields carry 6 digits), one record per term.
name: tool point, UFF 58
structure:
  frf_file: tool.uff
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
  dir: out/measured_uff
