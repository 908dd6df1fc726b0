# an unknown surface shape
# field: surface.shape
# exit: 2
# expect: plane
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.5}
surface: {shape: torus, stiffness: 1.0e4}
task:
  duration: 0.2
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 0.1}
  path: {profile: line, start: [0.0], end: [0.05]}
simulation: {mode: sampled, control_rate: 1000}
