# Spindle speed variation on the 1-DOF benchmark (slotting, down milling), at low speed.
# The structure and cut are those of benchmark_1dof_slot.yaml (Insperger & Stépán 2004):
# N = 2, Kt = 600 N/mm², Kr = 1/3, fn = 922 Hz, ζ = 0.011, k = 1.34005e6 N/m.
# A sinusoidal variation of ±10 % at 0.02 times the mean speed (a modulation period of 50
# revolutions, 100 tooth passes) about each speed of the grid. Below the main lobe (here
# lobes k ≈ 2 to 13) the lobes crowd together and the variation lifts the limit well above
# the constant-speed one, as Insperger & Stépán (2004) and Zatarain et al. (2008) report;
# near a lobe's pocket it can lower it. 160 steps per tooth period (the default, with
# Richardson extrapolation) keep the varied limit within 0.1 % of 320 steps at 4000 rpm;
# below about 3000 rpm (more vibration cycles per tooth period) they would need more.
name: 1-DOF benchmark, speed variation ±10 % at 0.02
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
  spindle_speed_rpm: {min: 4000, max: 12000, points: 100}
  depth_max_mm: 10
  spindle_speed_variation: {amplitude_ratio: 0.1, frequency_ratio: 0.02, waveform: sine}
output:
  dir: out/speed_variation
