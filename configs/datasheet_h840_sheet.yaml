# configs/datasheet_h840.yaml with the legs' actuator on its data sheet: joint centre to joint
# centre 235..440 mm, rated 250 N (the leg-force limit), 50 mm/s, 1 um steps, 1e7 N/m (the legs'
# stiffness). One design unit is 1 mm; the actuator is in SI. The data sheet of its cond(M) optimum:
#   stewart-opt run configs/datasheet_h840_sheet.yaml --out results/datasheet_h840
#   stewart-opt datasheet --from results/datasheet_h840 --out docs/datasheet_h840.md
name: datasheet_h840_sheet
variables:
  a1: {lower: 20, upper: 400}
  a2: {lower: 20, upper: 400}
  b1: {lower: 20, upper: 400}
  b2: {lower: 20, upper: 400}
  zp: {lower: 50, upper: 300}
gauge: {platform_radius: 100}
physics:
  unit_m: 0.001
  gravity_m_s2: 9.81
  payload: {mass_kg: 30, com: [0, 0, 50], inertia_kgm2: [0.1, 0.1, 0.15]}
  actuator: {name: h840_leg, length_m: [0.235, 0.440], force_N: 250, speed_m_s: 0.05, resolution_m: 1.0e-6,
             stiffness_N_per_m: 1.0e7}
workspace:
  translation: {x: [-50, 50], y: [-50, 50], z: [-25, 25]}
  rotation_deg: {roll: [-15, 15], pitch: [-15, 15], yaw: [-30, 30]}
  samples: corners
  verify: {grid: 3}
constraints:
  stroke_ratio: 1.8
  joint_angle_deg: {base: 60, platform: 60}
  base_radius: {max: 175}
  leg_clearance: 5
  natural_frequency_hz: {min: 40}
costs: [worst_condition_number]
initial_guesses:
  - {name: wide_base, a1: 150, a2: 40, b1: 150, b2: 50, zp: 120}
  - {name: tall, a1: 150, a2: 30, b1: 160, b2: 30, zp: 150}
  - {name: compact, a1: 140, a2: 60, b1: 140, b2: 60, zp: 100}
random_starts: {count: 2, seed: 0, low: 60, high: 200}
ipopt: {tol: 1.0e-8, max_iter: 300}
