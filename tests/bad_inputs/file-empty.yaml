# a file with comments only
# field: scenario
# exit: 2

