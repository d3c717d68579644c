# The tool point of two_direction_modes.yaml with its axes turned by 5° (cross terms xy = yx),
# noise-free, 200–3200 Hz; written by configs/make_measured_examples.py.
# Per-term accelerance [(m/s^2)/N] from one UFF 58b file (each term's record found by its
# response and reference directions), with a fitted modal model (vector fitting, Gustavsen &
# Semlyen (1999)) so that sweep.method sdm and `lobes verify` work on measured data. The fit
# error per term is printed and written to run.json.
name: tool point, fitted accelerance
structure:
  frf_files:
    xx: {path: tool_accel.uff, quantity: accelerance}
    yy: {path: tool_accel.uff, quantity: accelerance}
    xy: {path: tool_accel.uff, quantity: accelerance}
    yx: {path: tool_accel.uff, quantity: accelerance}
  fit: {modes: auto}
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
  dir: out/measured_fit
