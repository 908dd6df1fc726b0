# a list instead of a mapping
# field: scenario
# exit: 2
- name: a
- seed: 1
