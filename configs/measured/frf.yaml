# The tool point of two_direction_modes.yaml with its axes turned by 5° (cross terms xy = yx),
# noise-free, 200–3200 Hz; written by configs/make_measured_examples.py. Every measured_*
# config here gives the same boundary (tests/test_measured_formats.py).
# As CutPro .frf text, one file per term.
name: tool point, CutPro .frf
structure:
  frf_files:
    xx: {path: tool_xx.frf}
    yy: {path: tool_yy.frf}
    xy: {path: tool_xy.frf}
    yx: {path: tool_yx.frf, quantity: receptance}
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
  dir: out/measured_frf
