# The load changes during the run: the UR5 presses 10 N on the plane while sliding, and at
# t = 4 s it picks up a 3 kg part (the payload goes from 0.5 to 3.5 kg). The servos were tuned
# for the arm before the pickup and know nothing of it: adaptation brings the force back
# (docs/adaptation.md compares it with the estimates frozen, adaptation off, and no integral).
name: ur5-plane-payload-pickup
seed: 0
robot: {model: ur5, payload: 0.5}
surface: {shape: plane, point: [0.45, 0.1, 0.40], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 8.0
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 1.0}
  path: {profile: line, start: [0.0, 0.0], end: [0.1, 0.0]}
controller: {type: adaptive_decentralized, stiffness: known}
plant:
  disturbance: {constant: 0.2, position: 0.05, velocity: 0.02}
  payload_changes: [{time: 4.0, payload: 3.5}]
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.001}
