# AMB milling spindle of X. Qiao and X. Tang, "The Stability of Magnetic Levitation Milling
# System Based on Modal Decoupling Control" (2020), Table 1: m = 25.8 kg, J = 0.2251 kg m²,
# Jz = 0.3388 kg m², radial bearings at ∓150 mm, ks = 15.08e4 N/m, ki = 37.7 N/A; cutting
# N = 4, Kt = 2173 N/mm² (its §5). Rotor speeds 0, 6000 and 15000 rpm as in its Fig. 6,
# plus the speed-consistent boundary (rotor speed = spindle speed).
#
# The paper gives no controller gains, Kr, immersion or tool position. Assumed here:
# - tool point at +300 mm: 150 mm beyond bearing B, a short tool in a spindle nose;
# - both controllers put the translational mode at 150 Hz, ζ = 0.1, so they differ only in
#   how they treat tilt. Decentralized PID from that target: kp = (mω²/2 + ks)/ki =
#   3.08e5 A/m, kd = ζωm/ki = 64.5 A s/m per axis; its tilt mode then follows from the
#   geometry (238 Hz at rest, ζ ≈ 0.16);
# - modal decoupling places tilt independently at 400 Hz, ζ = 0.1 (pr = Jω², dr = 2ζJω),
#   the stiffer tilt that decoupling is for;
# - ideal amplifier and sensors, no loop delay, as in the paper's model. (With a 3 kHz
#   amplifier the 400 Hz modal tilt keeps only ζ ≈ 0.01: `lobes check` shows it.)
# - Kr = 0.3 (steel, a typical ratio), slotting in down milling (a_e/D = 1).
name: Qiao & Tang (2020) AMB spindle
structure:
  amb_spindle:
    rotor: {mass_kg: 25.8, transverse_inertia_kgm2: 0.2251, polar_inertia_kgm2: 0.3388}
    bearings:
      a_position_m: -0.15
      b_position_m: 0.15
      displacement_stiffness_n_per_m: 15.08e4
      current_stiffness_n_per_a: 37.7
    tool_position_m: 0.30
controllers:
  - name: decentralized PID
    decentralized:
      translation: {frequency_hz: 150, damping_ratio: 0.1}
  - name: modal decoupling
    modal:
      translation: {frequency_hz: 150, damping_ratio: 0.1}
      tilt: {frequency_hz: 400, damping_ratio: 0.1}
cutting:
  teeth: 4
  kt_n_per_mm2: 2173
  kr: 0.3
  radial_immersion: 1.0
  milling: down
sweep:
  method: zoa
  spindle_speed_rpm: {min: 1500, max: 16000, points: 2000}
  chatter_freq_hz: {min: 20, max: 1500, points: 20000}
  lobes: 40
  rotor_speeds_rpm: [0, 6000, 15000, spindle]
output:
  dir: out/qiao2020_amb_spindle
