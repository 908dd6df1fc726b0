# The Panda on a plane of unknown stiffness, low and far out (0.6 m from the base, 0.3 m up):
# the online planner starts from the self-motion posture the gains can hold, and its
# null-space term keeps the arm near it.
name: panda-plane-unknown-stiffness
seed: 0
robot: {model: panda, payload: 0.3}
surface: {shape: plane, point: [0.6, 0.0, 0.30], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 6.0
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 1.0}
  path: {profile: line, start: [0.0, -0.05], end: [0.0, 0.05]}
controller: {type: adaptive_decentralized, stiffness: unknown}
sensors: {force: {noise_std: 0.05, cutoff_hz: 100.0}}
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.001}
