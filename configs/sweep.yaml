# quadnav sweep: Monte Carlo over sets of IR range sensors (issue 6; docs/scaling.md).
#
#   quadnav sweep configs/sweep.yaml --out out/sweep [--threads N] [--shard i/n]
#
# Every set below x `runs` seeded flights of one scenario, each estimated by the full navigation
# filter (6-29 ... 6-35) with only that set's IR sensors. Run r's flight is seeded from
# (base_seed, r) alone, so every set is estimated on the same `runs` flights (common random
# numbers): differences between sets are not noise between flights. Every key is optional;
# unknown keys are errors. Relative paths are relative to this file's directory.

# Scenario YAML (configs/scenario.yaml schema) flown by every run; its `seed` is replaced by the
# run's seed. Empty or absent: the built-in 60-s default flight.
scenario: ""

# Estimation config (`quadnav estimate --config` schema: tuning, gates, ir_form, init window),
# loaded over the scenario's world (room, magnetic field, gravity, IR mounting offsets). Its
# score_after_s is replaced by the one below. Empty or absent: the thesis defaults (App. H-1).
estimator: ""

# "all" (the 63 non-empty subsets, ordered by mask: bit 0 = X1 ... bit 5 = Z2) or a list of
# sets, e.g. [X1-X2-Y1-Y2-Z1-Z2, X1-X2-Y1-Y2-Z1, X1-X2-Y1-Z1, X1-Y1-Y2-Z1, X1-Y1-Z1-Z2, X1-Y1-Z1]
# (the thesis's six experiments, H-1 ... H-6). A set is written as --ir writes it ('X1,Y1,Z1',
# quoted in a list, or X1-Y1-Z1) or as a list of names ([X1, Y1, Z1]); a flat list of single names
# such as [X1, Y1, Z1] is refused as ambiguous (one set or three?): write [[X1], [Y1], [Z1]].
ir_sets: all

# Seeded runs per set (N >= 1).
runs: 20

# Base seed (non-negative integer); run r flies with seed splitmix64(splitmix64(base_seed) + r).
base_seed: 1

# Errors before this time after the filter's initialisation are not scored (convergence) [s].
score_after_s: 5.0

# Spacing of the points along the flight where rank and condition number of W (6-19) are
# evaluated (the scenario flown with its own seed, as `quadnav observe --every`) [s].
observability_every_s: 1.0
