# The seed paper's example (Sec. III.B, Fig. 4): all four costs, the three Fig. 4 designs and
# perturbations of them as initial guesses, plus seeded random starts.
name: paper_fig4
variables:
  a1: {lower: 0.0, upper: 10.0}
  a2: {lower: 0.0, upper: 10.0}
  b1: {lower: 0.0, upper: 10.0}
  b2: {lower: 0.0, upper: 10.0}
  zp: {lower: 0.0, upper: 10.0}
three_points: {joints: [1, 3, 5]}
gauge: {platform_radius: 1.0}
costs: [condition_number, determinant, mean_singular_value, min_singular_value]
initial_guesses:
  - {name: fig4a, a1: 3.464, a2: 0.0, b1: 1.732, b2: 0.0, zp: 1.732}
  - {name: fig4b, a1: 2.0, a2: 0.7321, b1: 1.7321, b2: 0.0, zp: 1.0}
  - {name: fig4c, a1: 2.4495, a2: 0.0, b1: 1.414, b2: 0.518, zp: 1.0}
  - {name: fig4a_perturbed, a1: 3.3, a2: 0.15, b1: 1.8, b2: 0.1, zp: 1.6}
  - {name: fig4b_perturbed, a1: 2.1, a2: 0.6, b1: 1.65, b2: 0.12, zp: 1.1}
  - {name: fig4c_perturbed, a1: 2.3, a2: 0.2, b1: 1.5, b2: 0.45, zp: 0.9}
random_starts: {count: 40, seed: 0, low: 0.2, high: 3.0}
ipopt: {tol: 1.0e-8, max_iter: 1000}
