# an approach at 10^6 m/s: the plan's joint speeds exceed the arm's limits (was: ok with warnings)
# field: task.approach.speed
# exit: 2
# expect: beyond its limit
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.5}
surface: {shape: plane, point: [0.45, 0.0, -0.45], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 0.2
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 0.1}
  path: {profile: line, start: [0.0], end: [0.05]}
  approach: {height: 0.02, speed: 1.0e6}
simulation: {mode: sampled, control_rate: 1000}
