# Variable pitch against uniform pitch: an illustrative case, not a published one.
# The cutter is the kind Altintas, Engin & Budak (1999, J. Manuf. Sci. Eng. 121, 173–178)
# studied: 4 flutes, 19.05 mm, pitch angles alternating 70° and 110°. The structure (one
# mode per direction, equal in x and y) and the cutting coefficients are illustrative.
# Alternating pitches p1, p2 cancel the regeneration of a mode at f_c where
# f_c·(p2 − p1)/n = 1/2 revolution, n the speed in rev/s: 40° at ~1000 Hz gives ≈ 13,000 rpm.
# The same config without pitch_angles_deg is the uniform cutter (docs/variable_pitch.py
# draws both: docs/variable_pitch.png).
name: 4-flute 19.05 mm cutter, pitch 70/110/70/110 (illustrative)
structure:
  modes:
    x: [{frequency_hz: 1000, damping_ratio: 0.02, stiffness_n_per_m: 2.0e7}]
    y: [{frequency_hz: 1000, damping_ratio: 0.02, stiffness_n_per_m: 2.0e7}]
cutting:
  teeth: 4
  kt_n_per_mm2: 700
  kr: 0.3
  radial_immersion: 0.5
  milling: down
  tool_diameter_mm: 19.05
  pitch_angles_deg: [70, 110, 70, 110]
sweep:
  method: sdm
  spindle_speed_rpm: {min: 6000, max: 24000, points: 200}
  chatter_freq_hz: {min: 500, max: 2000, points: 20000}
  depth_max_mm: 20
output:
  dir: out/variable_pitch
