# Tap tests at three spindle speeds (UFF 58b, written by configs/make_measured_examples.py)
# of a tool point whose modes soften with speed, 4% in frequency at 30000 rpm. At each
# spindle speed the dynamics measured at that speed are used: the boundary is interpolated
# in 1/b between the measurement speeds, as for the AMB spindle's speed-consistent boundary.
# lobes.png draws each measurement's boundary and the speed-consistent one in bold. The
# spindle-speed range must lie within the measured speeds.
name: tool point measured at three speeds
structure:
  frf_by_spindle_speed:
    - {spindle_speed_rpm: 0, frf_file: tap_0rpm.uff}
    - {spindle_speed_rpm: 15000, frf_file: tap_15000rpm.uff}
    - {spindle_speed_rpm: 30000, frf_file: tap_30000rpm.uff}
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
  dir: out/measured_by_speed
