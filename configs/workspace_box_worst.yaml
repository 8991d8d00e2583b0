# configs/workspace_box.yaml with its two worst-case costs only: the scaling study of the
# exchange method (stewart-opt bench --workspace configs/workspace_box_worst.yaml --scaling),
# whose NLPs hold only the active poses. The conditioning index, a mean over all samples, keeps
# every sample in its NLP and so grows with them.
name: workspace_box_worst
variables:
  a1: {lower: 0.5, upper: 4.0}
  a2: {lower: 0.2, upper: 4.0}
  b1: {lower: 0.5, upper: 4.0}
  b2: {lower: 0.2, upper: 4.0}
  zp: {lower: 0.5, upper: 4.0}
gauge: {platform_radius: 1.0}
workspace:
  translation: {x: [-0.1, 0.1], y: [-0.1, 0.1], z: [-0.1, 0.1]}
  rotation_deg: {roll: [-5, 5], pitch: [-5, 5], yaw: [-5, 5]}
  samples: corners
  verify: {grid: 3}
constraints:
  stroke_ratio: 2.0
  joint_angle_deg: {base: 60, platform: 60}
  base_radius: {max: 2.0}
costs: [worst_condition_number, worst_min_singular_value]
initial_guesses:
  - {name: wide_base, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.5, zp: 1.2}
  - {name: tall, a1: 2.5, a2: 0.4, b1: 1.6, b2: 0.3, zp: 1.5}
  - {name: compact, a1: 1.8, a2: 0.6, b1: 1.4, b2: 0.6, zp: 1.0}
random_starts: {count: 2, seed: 0, low: 0.6, high: 2.0}
ipopt: {tol: 1.0e-8, max_iter: 300}
