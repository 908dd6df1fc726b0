# a force filter cut-off above half the control rate (1 kHz): the filter cannot act there
# field: sensors.force.cutoff_hz
# exit: 2
# expect: below half the control rate (500 Hz)
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.0}
surface: {shape: plane, point: [0.45, 0.0, -0.45], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 0.2
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 0.1}
  path: {profile: line, start: [0.0], end: [0.05]}
sensors: {force: {cutoff_hz: 5000}}
simulation: {mode: sampled, control_rate: 1000}
