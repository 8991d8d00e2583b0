# The H-840-like data sheet of configs/datasheet_h840.yaml as the sheet states its travel: each
# axis alone from the neutral pose (x, y +-50 mm, z +-25 mm, roll, pitch +-15 deg, yaw +-30 deg),
# rotations about a pivot 50 mm above the platform centre, designed once per actuator of a small
# catalogue. Each actuator's lengths (joint centre to joint centre) bound every leg over the
# travel, its force is the leg-force limit and its stiffness the legs'. One design unit is 1 mm.
#   stewart-opt run configs/datasheet_h840_catalogue.yaml --out results/datasheet_h840_catalogue
# writes one folder per actuator and catalogue.json (the table and the best feasible actuator).
name: datasheet_h840_catalogue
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
workspace:
  travel: {x: [-50, 50], y: [-50, 50], z: [-25, 25], roll: [-15, 15], pitch: [-15, 15], yaw: [-30, 30]}
  pivot: [0, 0, 50]
  verify: {grid: 3}
constraints:
  joint_angle_deg: {base: 60, platform: 60}
  base_radius: {max: 175}
  leg_clearance: 5
actuators:
  - {name: short_250N, length_m: [0.10, 0.16], force_N: 250, stiffness_N_per_m: 1.0e7}
  - {name: medium_250N, length_m: [0.13, 0.21], force_N: 250, stiffness_N_per_m: 1.0e7}
  - {name: long_400N, length_m: [0.17, 0.27], force_N: 400, stiffness_N_per_m: 2.0e7}
costs: [worst_condition_number]
initial_guesses:
  - {name: wide_base, a1: 150, a2: 40, b1: 150, b2: 50, zp: 120}
  - {name: tall, a1: 150, a2: 30, b1: 160, b2: 30, zp: 150}
  - {name: compact, a1: 140, a2: 60, b1: 140, b2: 60, zp: 100}
ipopt: {tol: 1.0e-8, max_iter: 300}
