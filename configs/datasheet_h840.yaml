# A hexapod to a data sheet like the H-840's, written in millimetres: travel +-50 mm in x and y,
# +-25 mm in z, +-15 deg in roll and pitch and +-30 deg in yaw (one box, its corners sampled),
# a 30 kg payload with its centre of mass 50 mm above the platform and inertia (0.1, 0.1, 0.15)
# kg m^2, legs of 1e7 N/m rated 250 N, a first resonance at 40 Hz or above everywhere, the legs'
# stroke ratio at most 1.8, joint angles at most 60 deg, the base within 175 mm radius, 5 mm
# between legs and a platform of 100 mm radius (the gauge). One design unit is 1 mm.
#   stewart-opt run configs/datasheet_h840.yaml --out results/datasheet_h840
#   stewart-opt bench --workspace configs/datasheet_h840.yaml
name: datasheet_h840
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
  leg_stiffness_N_per_m: 1.0e7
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
  leg_force_N: {max: 250}
  natural_frequency_hz: {min: 40}
costs: [worst_condition_number, worst_leg_force, lowest_natural_frequency]
initial_guesses:
  - {name: wide_base, a1: 150, a2: 40, b1: 150, b2: 50, zp: 120}
  - {name: tall, a1: 150, a2: 30, b1: 160, b2: 30, zp: 150}
  - {name: compact, a1: 140, a2: 60, b1: 140, b2: 60, zp: 100}
random_starts: {count: 2, seed: 0, low: 60, high: 200}
ipopt: {tol: 1.0e-8, max_iter: 300}
