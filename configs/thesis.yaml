# The thesis reproduction profile (docs/reliability.md, "Profiles"): the filters exactly as the
# thesis runs them, with none of the protections that `quadnav estimate`, `--fly-on estimate` and
# `sweep` use by default (chi-square gates, IR plausibility range, divergence supervisor, end of
# dead reckoning after an IMU gap, fusion timeout). The thesis's figures and tables, scripts/demo
# and the golden outputs use it:
#
#   quadnav estimate sensors.csv --reference truth.csv --filter full --config configs/thesis.yaml --out DIR
#   (the same as --profile thesis)
#
# The validity flags and the verdict are computed in both profiles: they never change an estimate.
profile: thesis
