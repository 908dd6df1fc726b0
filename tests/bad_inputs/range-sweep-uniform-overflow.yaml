# a uniform draw whose range overflows a float
# field: random.draws.robot.payload.uniform
# exit: 2
# expect: finite
# argv: sweep {case} --quiet --workers 1
base: base.yaml
random: {samples: 2, seed: 0, draws: {robot.payload: {uniform: [-1.0e308, 1.0e308]}}}
