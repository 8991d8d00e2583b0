# A designer's box: +-0.15 platform radii in x, y, z and +-8 deg in roll, pitch and yaw about the
# neutral pose, sampled at its 64 corners and the neutral pose (65 poses) and checked on the
# default 3-level verify grid (729 poses). Stroke ratio <= 1.8, joint angles <= 55 deg; the
# short sides a2, b2 stay >= 0.2 so that the joints of a pair stay apart. A benchmark of the
# workspace NLPs (stewart-opt bench --workspace configs/workspace_designer.yaml).
name: workspace_designer
variables:
  a1: {lower: 0.5, upper: 4.0}
  a2: {lower: 0.2, upper: 4.0}
  b1: {lower: 0.5, upper: 4.0}
  b2: {lower: 0.2, upper: 4.0}
  zp: {lower: 0.5, upper: 4.0}
gauge: {platform_radius: 1.0}
workspace:
  translation: {x: [-0.15, 0.15], y: [-0.15, 0.15], z: [-0.15, 0.15]}
  rotation_deg: {roll: [-8, 8], pitch: [-8, 8], yaw: [-8, 8]}
  samples: corners
  verify: {grid: 3}
constraints:
  stroke_ratio: 1.8
  joint_angle_deg: {base: 55, platform: 55}
costs: [worst_condition_number, worst_min_singular_value, conditioning_index]
initial_guesses:
  - {name: wide_base, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.5, zp: 1.2}
  - {name: tall, a1: 2.5, a2: 0.4, b1: 1.6, b2: 0.3, zp: 1.5}
  - {name: compact, a1: 1.8, a2: 0.6, b1: 1.4, b2: 0.6, zp: 1.0}
random_starts: {count: 7, seed: 0, low: 0.6, high: 2.0}
ipopt: {tol: 1.0e-8, max_iter: 300}
