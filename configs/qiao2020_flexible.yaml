# The AMB milling spindle of X. Qiao and X. Tang (2020) (see qiao2020_design.yaml for the
# bearings, the hardware and the cut) with a flexible rotor: a steel tube shaft and one
# rigid disk whose totals reproduce the paper's Table 1 rigid rotor, m = 25.8 kg,
# J = 0.2251 kg m² about the centre of mass, Jz = 0.3388 kg m² (to 1e-4; `lobes check`
# prints them). Assumed geometry (the paper gives none), positions along the shaft:
# - shaft from −160 mm (50 mm beyond bearing A) to +300 mm (the tool point), a Ø50/Ø42 mm
#   tube, with a Ø90/Ø40 mm hub from −50 to +50 mm under the motor rotor; steel,
#   E = 210 GPa, ρ = 7850 kg/m³, ν = 0.3;
# - the motor rotor and its laminations as one rigid disk of 20.159 kg at −7.2 mm, with its
#   own inertias 0.1712 kg m² (transverse) and 0.3331 kg m² (polar): what is left of
#   Table 1 after the shaft (5.64 kg, centre at +25.9 mm). It is equivalent to a steel ring
#   of Ø312/Ø187 mm, 53 mm long. Jz > J asks for that much: any axisymmetric body has
#   J_own ≥ Jz/2, so the whole rotor has J − Jz/2 = 0.056 kg m² left for its axial extent,
#   which keeps the shaft light;
# - the disk position puts the centre of mass at 0, so bearings at ±150 mm and the tool
#   at +300 mm are where the rigid model has them; sensors at the bearings.
#
# The loop on this rotor (sensors at the bearings, 3 kHz amplifier, 10 kHz sensors, 50 µs
# delay): the rigid model's decentralized PID (translation 150 Hz, ζ = 0.1, pure derivative,
# qiao2020_amb_spindle.yaml) is UNSTABLE here, by the second and third bending modes:
# 3.4 kHz, ζ = −0.115 (`lobes sweep` refuses it, exit 2). The phase lag of amplifier,
# sensor and delay at 3 kHz (about 115°) turns the derivative action into a negative damper
# there, and a PID has no phase to give back: only less gain at 3 kHz helps. A scan of
# decentralized PIDs (translation 15–150 Hz, ζ 0.05–0.5, derivative filter 100 Hz–pure)
# found none stable up to 16000 rpm above a 20 Hz translation; the one below leaves the
# most damping: translation 15 Hz, ζ = 0.1, derivative filter 300 Hz. The bending modes keep
# ζ ≈ 0.002 of their own 0.005 (`lobes check` warns) and the spindle is far too soft to cut:
# `lobes sweep` runs and gives an absolute limit of 0.76 µm, set by the 15 Hz suspension. A
# notch or roll-off filter is what this rotor needs. The rigid-body modes lie near 15 Hz, so
# the chatter grid starts at 5 Hz.
name: Qiao & Tang (2020) AMB spindle, flexible rotor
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
output:
  dir: out/qiao2020_flexible
