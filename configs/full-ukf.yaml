# The full filter on the sigma-point engine (docs/estimation.md, "Sigma-point engine"): every other
# key keeps its default (configs/estimate.yaml lists them all).
#   quadnav estimate sensors.csv --filter full --config configs/full-ukf.yaml --out DIR
full:
  engine: ukf
  ukf:
    alpha: 1.0            # [1e-4, 1]
    beta: 2.0             # >= 0
    kappa: 0.0            # [-14, 100]
    skip_ambiguous: true  # skip (and count) an IR sample whose sigma points' rays meet different walls
