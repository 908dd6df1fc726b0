# a bare word instead of a mapping
# field: scenario
# exit: 2
planar2
