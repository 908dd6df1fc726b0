# A Franka Panda presses 8 N on a compliant horizontal plane while sliding 10 cm. With the
# former gain design (the model's diagonal inertia, zero-torque start) the Panda diverged within
# 9 ms at this and most other contact points; with the drives' measured inertias and the
# bumpless start it runs at all of them (tests/test_scenario.py tries four).
name: panda-plane-known-stiffness
seed: 0
robot: {model: panda, payload: 0.3}
surface: {shape: plane, point: [0.45, 0.0, 0.4], normal: [0, 0, 1], stiffness: 5.0e3}
task:
  duration: 5.0
  force: {profile: ramp, start: 2.0, end: 8.0, duration: 1.0}
  path: {profile: line, start: [0.0, 0.0], end: [0.1, 0.0]}
controller: {type: adaptive_decentralized, stiffness: known}
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.001}
