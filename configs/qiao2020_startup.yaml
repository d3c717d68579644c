# Qiao & Tang (2020) (the AMB electric-spindle milling paper, Figs. 4-5): start-up at speed, the rotor
# released from an offset with the controller off, switched on at 0.02 s; tool (workpiece)
# point x, y and orbit under decentralized PID and under modal decoupling.
# Rotor and bearings: Qiao & Tang (2020) Table 1 (m = 25.8 kg, J = 0.2251, Jz = 0.3388 kg m², bearings
# at +-150 mm, air gap 0.4 mm, ks = 1.508e5 N/m, ki = 37.7 N/A). The exact magnet force needs
# the magnet design, which the paper does not give; bias current i0 = ks g0/ki = 1.6 A,
# 57 turns and 1.0e-3 m² poles reproduce ks, ki to 0.1% (Eqs. (1)-(4)).
# Assumptions (not in the paper): tool point at 0.30 m; rotor speed 15000 rpm (the paper's
# second speed); initial offset 20 / 30 µm at bearings A / B in x; PID gains for a 150 Hz,
# zeta = 0.1 translation target (kp = 3.08e5 A/m, kd = 64.5 A s/m, docs/theory.md §3); modal
# decoupling 150 Hz / 0.1 translation, 400 Hz / 0.1 tilt (the paper gives no gains). Linear
# bearing force, unlimited current, as the paper. For the exact magnet force set
# nonlinear_bearing: true, and then limit the coil currents to the bias (current_limit_a: 1.6):
# a coil current cannot reverse, and without the limit the exact force lets the rotor touch
# down (docs/simulation.md). No axial bearing data: z is not simulated.
name: Qiao & Tang (2020) start-up at the tool point (Figs. 4-5)
structure:
  amb_spindle:
    rotor: {mass_kg: 25.8, transverse_inertia_kgm2: 0.2251, polar_inertia_kgm2: 0.3388}
    bearings:
      a_position_m: -0.15
      b_position_m: 0.15
      air_gap_m: 4.0e-4
      bias_current_a: 1.6
      turns: 57
      pole_area_m2: 1.0e-3
    tool_position_m: 0.30
controllers:
  - name: decentralized PID
    decentralized: {kp_a_per_m: 3.08e+5, kd_as_per_m: 64.5}
  - name: modal decoupling
    modal:
      translation: {frequency_hz: 150, damping_ratio: 0.1}
      tilt: {frequency_hz: 400, damping_ratio: 0.1}
cutting: {teeth: 4, kt_n_per_mm2: 2173, kr: 0.3, radial_immersion: 0.5, milling: down}
sweep:
  method: zoa
  spindle_speed_rpm: {min: 5000, max: 20000, points: 100}
  chatter_freq_hz: {min: 10, max: 2000, points: 4000}
  lobes: 12   # lobe k reaches down to about f_max/(N(k+1)): enough for the lowest speed
  rotor_speeds_rpm: [15000]
simulation:
  scenario: startup
  duration_s: 0.3
  sample_rate_hz: 10000
  rotor_speed_rpm: 15000
  nonlinear_bearing: false
  startup: {offset_mm: [0.02, 0.03, 0.0, 0.0], switch_on_s: 0.02}
output:
  dir: out/qiao2020_startup
