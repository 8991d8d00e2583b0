# A hexapod to a data sheet: carry 40 kg with its centre of mass 30 mm above the platform, under
# its weight alone and with a tool's cutting force (60 N sideways, 100 N down, 2 N m of roll), over +-10 mm in x, y, z and +-5 deg in roll and pitch, with legs
# rated 180 N, a first resonance at 110 Hz or above everywhere, 20 N/um legs, the legs' stroke
# ratio at most 1.5, joint angles at most 60 deg and the base within 200 mm radius.
# One design unit is 0.1 m (the gauge makes the platform circumradius 100 mm).
#   stewart-opt run configs/datasheet_demo.yaml --out results/datasheet_demo
#   stewart-opt evaluate --design a1=..,a2=..,b1=..,b2=..,zp=.. --workspace configs/datasheet_demo.yaml
name: datasheet_demo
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
  leg_stiffness_N_per_m: 2.0e7
workspace:
  translation: {x: [-0.1, 0.1], y: [-0.1, 0.1], z: [-0.1, 0.1]}
  rotation_deg: {roll: [-5, 5], pitch: [-5, 5]}
  samples: corners
  verify: {grid: 3}
constraints:
  stroke_ratio: 1.5
  joint_angle_deg: {base: 60, platform: 60}
  base_radius: {max: 2.0}
  leg_force_N: {max: 180}
  natural_frequency_hz: {min: 110}
costs: [worst_condition_number, worst_leg_force, lowest_natural_frequency]
initial_guesses:
  - {name: wide_base, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.5, zp: 1.2}
  - {name: tall, a1: 2.5, a2: 0.4, b1: 1.6, b2: 0.3, zp: 1.5}
  - {name: compact, a1: 1.8, a2: 0.6, b1: 1.4, b2: 0.6, zp: 1.0}
random_starts: {count: 2, seed: 0, low: 0.6, high: 2.0}
ipopt: {tol: 1.0e-8, max_iter: 300}
