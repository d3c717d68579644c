# 1-DOF milling benchmark, slotting (a_e/D = 1), down milling.
# Source: T. Insperger and G. Stépán, "Updated semi-discretization method for periodic
# delay-differential equations with discrete delay", Int. J. Numer. Meth. Engng 61 (2004)
# 117–141, and the full-discretization papers that reuse it (Ding et al. 2010):
# N = 2, Kt = 6e8 N/m² (600 N/mm²), Kn = 2e8 N/m² (Kr = 1/3), fn = 922 Hz, ζ = 0.011,
# m = 0.03993 kg, so k = m (2π fn)² = 1.34005e6 N/m; one mode in the feed direction x.
# Zero-order closed form for this case: min b_lim = 8kζ(1+ζ)/(N Kt Kr) = 0.298 mm.
name: 1-DOF benchmark, slotting, SDM on 12 speeds (golden-file check)
structure:
  modes:
    x: [{frequency_hz: 922, damping_ratio: 0.011, stiffness_n_per_m: 1.34005e6}]
    y: []
cutting:
  teeth: 2
  kt_n_per_mm2: 600
  kr: 0.333333333333
  radial_immersion: 1.0
  milling: down
sweep:
  method: sdm
  spindle_speed_rpm: {min: 5000, max: 25000, points: 12}
  chatter_freq_hz: {min: 600, max: 1600, points: 20000}
  lobes: 30
output:
  dir: out/golden_sdm
