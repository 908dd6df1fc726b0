# grid: false (was: the base ran alone)
# field: grid
# exit: 2
# expect: non-empty mapping
# argv: sweep {case} --quiet --workers 1
base: base.yaml
grid: false
