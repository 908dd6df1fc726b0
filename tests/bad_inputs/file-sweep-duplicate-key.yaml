# a sweep file with a key twice: the key and its lines are named
# field: grid
# exit: 2
# expect: line 8 | line 7
# argv: sweep {case} --quiet
base: no-such-base.yaml
grid: {surface.stiffness: [3000.0]}
grid: {surface.stiffness: [4000.0]}
