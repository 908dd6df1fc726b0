# unknown stiffness, surface out of reach
# field: task.path
# exit: 2
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.5}
surface: {shape: plane, point: [5.0, 0.0, -5.0], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 0.2
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 0.1}
  path: {profile: line, start: [0.0], end: [0.05]}
controller: {stiffness: unknown}
simulation: {mode: sampled, control_rate: 1000}
