# A constrained design over a workspace: a box of +-0.2 platform radii in translation and
# +-10 deg in roll and pitch about the neutral pose (yaw fixed, to keep the run short), sampled
# at its 32 corners and the neutral pose and checked on a 3-level grid (243 poses). The legs' stroke ratio, the joint angles and
# the base size are limited, and the short sides a2, b2 are kept >= 0.2 so that the joints of a
# pair stay apart (without such a bound the optimum collapses the pairs into a 3-3 platform).
name: workspace_demo
variables:
  a1: {lower: 0.5, upper: 4.0}
  a2: {lower: 0.2, upper: 4.0}
  b1: {lower: 0.5, upper: 4.0}
  b2: {lower: 0.2, upper: 4.0}
  zp: {lower: 0.5, upper: 4.0}
gauge: {platform_radius: 1.0}
workspace:
  translation: {x: [-0.2, 0.2], y: [-0.2, 0.2], z: [-0.2, 0.2]}
  rotation_deg: {roll: [-10, 10], pitch: [-10, 10]}
  samples: corners
  verify: {grid: 3}
constraints:
  stroke_ratio: 2.0
  joint_angle_deg: {base: 60, platform: 60}
  base_radius: {max: 2.0}
costs: [worst_condition_number, worst_min_singular_value, conditioning_index]
initial_guesses:
  - {name: wide_base, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.5, zp: 1.2}
  - {name: tall, a1: 2.5, a2: 0.4, b1: 1.6, b2: 0.3, zp: 1.5}
  - {name: compact, a1: 1.8, a2: 0.6, b1: 1.4, b2: 0.6, zp: 1.0}
random_starts: {count: 2, seed: 0, low: 0.6, high: 2.0}
ipopt: {tol: 1.0e-8, max_iter: 300}
