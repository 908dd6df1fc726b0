# a misspelt required field (stifness for stiffness): the error names the missing field and
# the key that was set instead
# field: surface.stiffness
# exit: 2
# expect: this field is required | surface.stifness is set: a typo?
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.0}
surface: {shape: plane, point: [0.45, 0.0, -0.45], normal: [0, 0, 1], stifness: 1.0e4}
task:
  duration: 0.2
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 0.1}
  path: {profile: line, start: [0.0], end: [0.05]}
simulation: {mode: sampled, control_rate: 1000}
