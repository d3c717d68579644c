# `lobes design` on the flexible rotor of configs/qiao2020_flexible.yaml (the Qiao & Tang
# (2020) AMB milling spindle with an assumed steel shaft and motor disk that reproduce its
# Table 1 mass properties; the geometry and the hardware are stated there): the modal
# controller is searched together with a notch and a second-order low pass in series with
# each bearing axis, every damping and sensitivity constraint evaluated on the flexible
# closed loop (bending modes, filters, amplifier, sensors, 50 µs delay) from 0 to 16000 rpm.
# The bending class must keep half of its own 0.5 % damping (the default), the main class
# 5 %. The ranges are assumed: the notch and the low pass around the second and third
# bending modes (3.0 and 3.4 kHz), where the loop's phase lag turns derivative action into
# negative damping.
name: Qiao & Tang (2020) AMB spindle, flexible rotor, designed controller with filters
structure:
  amb_spindle:
    rotor:
      shaft:
        material: {youngs_modulus_pa: 2.1e11, density_kg_m3: 7850, poisson_ratio: 0.3}
        sections:
          - {z_start_m: -0.16, z_end_m: -0.05, outer_diameter_m: 0.050, inner_diameter_m: 0.042}
          - {z_start_m: -0.05, z_end_m: 0.05, outer_diameter_m: 0.090, inner_diameter_m: 0.040}
          - {z_start_m: 0.05, z_end_m: 0.30, outer_diameter_m: 0.050, inner_diameter_m: 0.042}
      disks:
        - {position_m: -0.0072, mass_kg: 20.159, transverse_inertia_kgm2: 0.1712, polar_inertia_kgm2: 0.3331}
      modal_damping_ratio: 0.005
    bearings:
      a_position_m: -0.15
      b_position_m: 0.15
      displacement_stiffness_n_per_m: 15.08e4
      current_stiffness_n_per_a: 37.7
    tool_position_m: 0.30
    amplifier_bandwidth_hz: 3000
    sensor_bandwidth_hz: 10000
    loop_delay_s: 50.0e-6
controllers:
  - name: soft PID
    decentralized:
      translation: {frequency_hz: 15, damping_ratio: 0.1}
      derivative_filter_hz: 300
cutting:
  teeth: 4
  kt_n_per_mm2: 2173
  kr: 0.3
  radial_immersion: 1.0
  milling: down
sweep:
  method: zoa
  spindle_speed_rpm: {min: 1500, max: 16000, points: 1000}
  chatter_freq_hz: {min: 5, max: 5000, points: 10000}
  lobes: 50
  rotor_speeds_rpm: [spindle]
design:
  controller: modal
  bounds:
    translation_hz: [50, 300]
    tilt_hz: [50, 400]
    derivative_filter_hz: [500, 9000]
  filters:
    - notch: {frequency_hz: [2500, 4500], width_hz: [100, 2000], depth_db: [3, 30]}
    - low_pass: {frequency_hz: [800, 4000], damping_ratio: [0.15, 1.0]}
  constraints:
    min_damping_ratio: 0.05
    max_sensitivity: 3.0
  objective: absolute_limit
output:
  dir: out/qiao2020_flexible_design
