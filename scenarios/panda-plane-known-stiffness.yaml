# A Franka Panda (7 joints, fingers locked) presses on a compliant plane and slides 10 cm along
# it. The planner picks the posture on the arm's self-motion that the per-joint gains can hold
# (robot.posture: coupling, the default; docs/derivation.md §8): the IK solution nearest the
# "ready" posture has joints 1 and 3 almost in line here, and `adcc validate` refuses it.
name: panda-plane-known-stiffness
seed: 0
robot: {model: panda, payload: 0.3}
surface: {shape: plane, point: [0.45, 0.0, 0.40], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 5.0
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 1.0}
  path: {profile: line, start: [0.0, 0.0], end: [0.1, 0.0]}
controller: {type: adaptive_decentralized, stiffness: known}
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.001}
