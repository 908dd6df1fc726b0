# a sweep file with a base only
# field: sweep
# exit: 2
# expect: to vary
# argv: sweep {case} --quiet --workers 1
base: base.yaml

