# A small parameter sweep: how the best |det M| and mean singular value of M depend on the size of
# the triangle of the three points T (equilateral, circumradius 0.5 to 1.5 platform radii; 1.0 is
# T = B1, B3, B5 of a triangular platform) and on an upper bound on the neutral height zp.
#   stewart-opt sweep configs/sweep_demo.yaml --out results/sweep_demo [--workers N | --scheduler tcp://HOST:PORT]
name: sweep_demo
base:
  costs: [determinant, mean_singular_value]
  random_starts: {count: 6, seed: 0}
grid:
  three_points.coordinates:
    - [[0.5, 0.0], [-0.25, 0.433013], [-0.25, -0.433013]]
    - [[0.75, 0.0], [-0.375, 0.649519], [-0.375, -0.649519]]
    - [[1.0, 0.0], [-0.5, 0.866025], [-0.5, -0.866025]]
    - [[1.5, 0.0], [-0.75, 1.299038], [-0.75, -1.299038]]
  variables.zp.upper: [0.15, 10.0]
front: {x: zp, y: best}   # the lowest platform against the best value, over the grid points
