# The load changes with the posture: the UR5 presses 10 N on the plane while it slides 40 cm
# across it, from close to the base to far out, so that the gravity torque on the shoulder and
# the elbow grows along the way. The servos were tuned at the start posture; adaptation follows
# the load (docs/adaptation.md compares it with adaptation off).
name: ur5-plane-long-stroke
seed: 0
robot: {model: ur5, payload: 0.5}
surface: {shape: plane, point: [0.45, 0.1, 0.40], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 8.0
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 1.0}
  path: {profile: line, start: [-0.2, 0.0], end: [0.2, 0.0]}
controller: {type: adaptive_decentralized, stiffness: known}
plant:
  disturbance: {constant: 0.2, position: 0.05, velocity: 0.02}
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.001}
