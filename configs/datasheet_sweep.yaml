# How the best worst-case cond(M) of configs/datasheet_demo.yaml moves as its force and frequency
# limits tighten (the other limits, the payload and the workspace as there).
#   stewart-opt sweep configs/datasheet_sweep.yaml --out results/datasheet_sweep
name: datasheet_sweep
base:
  name: datasheet_point
  variables:
    a1: {lower: 0.2, upper: 4.0}
    a2: {lower: 0.2, upper: 4.0}
    b1: {lower: 0.2, upper: 4.0}
    b2: {lower: 0.2, upper: 4.0}
    zp: {lower: 0.5, upper: 3.0}
  gauge: {platform_radius: 1.0}
  physics:
    unit_m: 0.1
    gravity_m_s2: 9.81
    payload: {mass_kg: 40, com: [0, 0, 0.3], inertia_kgm2: [0.4, 0.4, 0.6]}
    wrenches: [[0, 60, -100, 2, 0, 0]]
    leg_stiffness_N_per_m: 2.0e+7  # sweep files are read as YAML 1.1: the exponent needs its sign
  workspace:
    translation: {x: [-0.1, 0.1], y: [-0.1, 0.1], z: [-0.1, 0.1]}
    rotation_deg: {roll: [-5, 5], pitch: [-5, 5]}
    samples: corners
    verify: {grid: 3}
  constraints:
    stroke_ratio: 1.5
    joint_angle_deg: {base: 60, platform: 60}
    base_radius: {max: 2.0}
    leg_force_N: {max: 1000}
    natural_frequency_hz: {min: 1}
  costs: [worst_condition_number]
  initial_guesses:
    - {name: wide_base, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.5, zp: 1.2}
    - {name: tall, a1: 2.5, a2: 0.4, b1: 1.6, b2: 0.3, zp: 1.5}
  ipopt: {tol: 1.0e-8, max_iter: 300}
grid:
  constraints.leg_force_N.max: [1000, 175, 165]
  constraints.natural_frequency_hz.min: [1, 110, 118]
