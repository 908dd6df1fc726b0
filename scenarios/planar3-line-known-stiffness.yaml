# A 3-joint planar arm holds its tool normal to a compliant line (plane z = -0.45 m seen in the
# x–z plane) and presses 10 N while it slides 10 cm along it (position and orientation: three
# task rows for three joints). The controller knows k_f, nothing of the arm's masses.
name: planar3-line-known-stiffness
seed: 0
robot: {model: planar3, payload: 0.3}
surface: {shape: plane, point: [0.45, 0.0, -0.45], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 5.0
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 1.0}
  path: {profile: line, start: [0.0], end: [0.1]}
controller: {type: adaptive_decentralized, stiffness: known}
plant: {disturbance: {constant: [0.5, 0.2, 0.05], position: [0.1, 0.1, 0.02], velocity: [0.05, 0.05, 0.01]}}
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.00025}
