# A time-varying load: a torque of 4 N·m on the shoulder and 2.5 N·m on the elbow (0.5 N·m on
# joint 4) that varies as a sine with a 2 s period, while the UR5 presses 10 N on the plane and
# slides 10 cm. No constant estimate can cancel it (docs/adaptation.md: what adaptation does
# and does not do here).
name: ur5-plane-sine-disturbance
seed: 0
robot: {model: ur5, payload: 0.5}
surface: {shape: plane, point: [0.45, 0.1, 0.40], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 8.0
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 1.0}
  path: {profile: line, start: [0.0, 0.0], end: [0.1, 0.0]}
controller: {type: adaptive_decentralized, stiffness: known}
plant:
  disturbance:
    constant: 0.2
    position: 0.05
    velocity: 0.02
    sine: {amplitude: [0.0, 4.0, 2.5, 0.5, 0.0, 0.0], period: 2.0}
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.001}
