# `lobes design` on the AMB milling spindle of X. Qiao and X. Tang (2020), Table 1 (see
# qiao2020_amb_spindle.yaml for the spindle, cutting and the assumed tool position), here
# with real hardware and a real tool:
# - a 3 kHz current amplifier, 10 kHz displacement sensors and a 50 µs loop delay
#   (a 20 kHz digital controller: one sample of computation plus the zero-order hold),
#   typical of industrial AMB drives;
# - a tool and holder mode relative to the spindle nose of 2.2 kHz, ζ = 0.025,
#   k = 3e7 N/m in x and 2.3 kHz, ζ = 0.025, k = 3.5e7 N/m in y: the first bending mode of
#   a short carbide end mill (Ø 16 mm, ~60 mm stick-out) in a shrink-fit holder lies
#   at 1.5–3 kHz with 2–3 % damping and 2e7–5e7 N/m at its tip; slightly stiffer and
#   higher in y so that the two directions are not exactly alike.
# The starting controllers are the bundled decentralized PID and a modal decoupling whose
# tilt stays stable on this hardware (250 Hz; the bundled 400 Hz tilt is unstable here).
name: Qiao & Tang (2020) AMB spindle, real hardware, designed controller
structure:
  amb_spindle:
    rotor: {mass_kg: 25.8, transverse_inertia_kgm2: 0.2251, polar_inertia_kgm2: 0.3388}
    bearings:
      a_position_m: -0.15
      b_position_m: 0.15
      displacement_stiffness_n_per_m: 15.08e4
      current_stiffness_n_per_a: 37.7
    tool_position_m: 0.30
    amplifier_bandwidth_hz: 3000
    sensor_bandwidth_hz: 10000
    loop_delay_s: 50.0e-6
    tool_modes:
      x: [{frequency_hz: 2200, damping_ratio: 0.025, stiffness_n_per_m: 3.0e7}]
      y: [{frequency_hz: 2300, damping_ratio: 0.025, stiffness_n_per_m: 3.5e7}]
controllers:
  - name: decentralized PID
    decentralized:
      translation: {frequency_hz: 150, damping_ratio: 0.1}
  - name: modal decoupling
    modal:
      translation: {frequency_hz: 150, damping_ratio: 0.1}
      tilt: {frequency_hz: 250, damping_ratio: 0.1}
cutting:
  teeth: 4
  kt_n_per_mm2: 2173
  kr: 0.3
  radial_immersion: 1.0
  milling: down
sweep:
  method: zoa
  spindle_speed_rpm: {min: 1500, max: 16000, points: 1000}
  chatter_freq_hz: {min: 20, max: 5000, points: 10000}
  lobes: 50
  rotor_speeds_rpm: [spindle]
design:
  controller: modal
  constraints:
    min_damping_ratio: 0.05
    max_sensitivity: 3.0
  objective: absolute_limit
output:
  dir: out/qiao2020_design
