# Controller filters on the AMB spindle of X. Qiao and X. Tang, "The Stability of Magnetic
# Levitation Milling System Based on Modal Decoupling Control" (2020), Table 1 (rigid rotor,
# bearings at ∓150 mm, ks = 15.08e4 N/m, ki = 37.7 N/A; cutting N = 4, Kt = 2173 N/mm²), with
# a 3 kHz current amplifier and 10 kHz sensors as in configs/qiao2020_design.yaml.
#
# The paper has no filters; the numbers here are illustrative, and assumed:
# - the decentralized PID of configs/qiao2020_amb_spindle.yaml (150 Hz, ζ = 0.1 in
#   translation: kp = 3.08e5 A/m, kd = 64.5 A s/m);
# - the same PID with a 20 dB notch at 777 Hz, 150 Hz wide (where the first free-free bending
#   mode of configs/qiao2020_flexible.yaml lies), a 2.5 kHz second-order low pass to roll off
#   the derivative, and a lead-lag (400 Hz zero, 1200 Hz pole) that returns some of the phase
#   the two take at the suspension modes;
# - the PID's proportional and derivative terms as a transfer function with a 5 kHz roll-off
#   on the derivative: C(s) = (kd + kp/ωd) s + kp over s/ωd + 1, ωd = 2π·5000 rad/s.
# - Kr = 0.3, slotting in down milling (a_e/D = 1), as in configs/qiao2020_amb_spindle.yaml.
name: Qiao & Tang (2020) AMB spindle with controller filters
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
controllers:
  - name: decentralized PID
    decentralized:
      translation: {frequency_hz: 150, damping_ratio: 0.1}
  - name: PID with notch, low pass and lead-lag
    decentralized:
      translation: {frequency_hz: 150, damping_ratio: 0.1}
    filters:
      - notch: {frequency_hz: 777, width_hz: 150, depth_db: 20}
      - low_pass: {frequency_hz: 2500, damping_ratio: 0.7}
      - lead_lag: {zero_hz: 400, pole_hz: 1200}
  - name: transfer function
    transfer_function: {numerator: [74.3, 3.08e5], denominator: [3.183e-5, 1]}
cutting:
  teeth: 4
  kt_n_per_mm2: 2173
  kr: 0.3
  radial_immersion: 1.0
  milling: down
sweep:
  method: zoa
  spindle_speed_rpm: {min: 1500, max: 16000, points: 1000}
  chatter_freq_hz: {min: 20, max: 3000, points: 10000}
  lobes: 40
  rotor_speeds_rpm: [0, spindle]
output:
  dir: out/qiao2020_filters
