# A small parameter sweep: how the best cond(M) and |det M| change with a lower bound on the base
# short side a2 and an upper bound on the platform height zp.
#   stewart-opt sweep configs/sweep_demo.yaml --out results/sweep_demo [--workers N | --scheduler tcp://HOST:PORT]
name: sweep_demo
base:
  costs: [condition_number, determinant]
  random_starts: {count: 6, seed: 0}
grid:
  variables.a2.lower: [0.0, 0.5, 1.0]
  variables.zp.upper: [0.5, 1.0, 2.0]
front: {x: variables.zp.upper, y: best}
