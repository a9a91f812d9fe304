# The golden UKF run (tests/golden/README.md): the full filter on the sigma-point engine, every
# other key at its default. A copy of configs/full-ukf.yaml, kept here so that the golden files
# depend only on files in this folder and on the defaults.
full:
  engine: ukf
  ukf:
    alpha: 1.0
    beta: 2.0
    kappa: 0.0
    skip_ambiguous: true
