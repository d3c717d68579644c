# Li & Zeng (2023) (B. Li and L. Zeng 2023, "Position Decoupling Control of Rigid Rotor of AMB"),
# §5.3, Fig. 11: square-wave reference on x_B at 10 rad/s around 0.14 mm, the other radial axes
# at 0.125 mm. The paper prints the amplitude as "0.14 +- 0.3 mm", which would swing x_B to
# -0.16 mm and 0.44 mm; read here as +-0.03 mm (0.11 .. 0.17 mm, docs/simulation.md). The
# paper shows SMC only; PD and fuzzy PD are added for comparison.
# Rotor and bearings: Li & Zeng (2023) Table 1 (stiffnesses as magnitudes, docs/theory.md §2). Sensors
# collocated with the bearings (the paper integrates them in the bearing planes).
# Assumptions (not in the paper): tool point 0.2 m from the centre of mass (the paper has no
# tool); SMC reaching gain k = 200 1/s and boundary layer 1e-3 m/s (docs/simulation.md);
# 10 kHz sampling with zero-order hold and hold compensation; rotor at rest, as in the paper
# (it neglects gyroscopics below 60000 rpm: rotor_speed_rpm shows how much comes back).
# The cutting and sweep sections only make the file a valid main config (a small sweep).
name: Li & Zeng (2023) square-wave tracking (Fig. 11)
structure:
  amb_spindle:
    rotor: {mass_kg: 2.8, transverse_inertia_kgm2: 0.0214, polar_inertia_kgm2: 7.646e-4}
    bearings:
      a_position_m: -0.1217
      b_position_m: 0.13383
      displacement_stiffness_n_per_m: 3.2368e+5
      current_stiffness_n_per_a: 43.7931
    tool_position_m: 0.2
controllers:
  - name: PD
    output_feedback_decoupling: {law: pd, kp_per_s2: 150, kd_per_s: 20}
  - name: fuzzy PD
    output_feedback_decoupling:
      law: fuzzy_pd
      kp_per_s2: 150
      kd_per_s: 20
      error_range_m: 2.5e-5
      error_rate_range_m_per_s: 5.0e-5
      delta_kp_range_per_s2: 30
      delta_kd_range_per_s: 20
  - name: SMC
    output_feedback_decoupling:
      law: sliding_mode
      surface_slope_per_s: 100
      switching_gain_m_per_s2: 0.001
      reaching_gain_per_s: 200
      boundary_layer_m_per_s: 0.001
cutting: {teeth: 2, kt_n_per_mm2: 600, kr: 0.3, radial_immersion: 0.5, milling: down}
sweep:
  method: zoa
  spindle_speed_rpm: {min: 5000, max: 20000, points: 100}
  chatter_freq_hz: {min: 5, max: 2000, points: 4000}
  lobes: 12   # lobe k reaches down to about f_max/(N(k+1)): enough for the lowest speed
  rotor_speeds_rpm: [0]
simulation:
  scenario: tracking
  duration_s: 2.0
  sample_rate_hz: 10000
  rotor_speed_rpm: 0
  axial_bearing: {displacement_stiffness_n_per_m: 6.2359e+6, current_stiffness_n_per_a: 748.3099}
  tracking: {mean_mm: 0.14, amplitude_mm: 0.03, frequency_rad_per_s: 10, others_mm: 0.125}
output:
  dir: out/li2023_tracking
