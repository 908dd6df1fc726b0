# 10^12 random samples: refused before any is drawn
# field: random.samples
# exit: 2
# expect: at most 100,000 runs
# argv: sweep {case} --quiet --workers 1
base: base.yaml
random: {samples: 1000000000000, seed: 0, draws: {robot.payload: {uniform: [0.0, 1.0]}}}
