# a payload 100 times the UR5's rated 5 kg: the coupling check refuses the run and names the
# payload, not the check's own setting
# field: robot.payload
# exit: 2
# expect: rated 5 kg | coupling check
name: bad-input
seed: 0
robot: {model: ur5, payload: 500.0}
surface: {shape: plane, point: [0.45, 0.1, 0.40], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 0.2
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 0.1}
  path: {profile: line, start: [0.0, 0.0], end: [0.004, 0.0]}
controller: {type: adaptive_decentralized, stiffness: known}
simulation: {mode: sampled, control_rate: 1000}
