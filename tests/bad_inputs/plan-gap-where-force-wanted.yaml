# the surface is only where no force is wanted yet: a gap over the rest of the path
# field: surface.gaps
# exit: 2
# expect: never touch
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.5}
surface: {shape: plane, point: [0.45, 0.0, -0.45], normal: [0, 0, 1], stiffness: 1.0e4, gaps: [{from: 0.01, to: 1.0}]}
task:
  duration: 0.2
  force: {profile: steps, times: [0.0, 0.15], values: [0.0, 10.0], smoothing: 0.02}
  path: {profile: line, start: [0.0], end: [0.05]}
simulation: {mode: sampled, control_rate: 1000}
