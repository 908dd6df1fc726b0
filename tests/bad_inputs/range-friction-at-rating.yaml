# Coulomb friction equal to a joint's rated torque (planar2: 60 N·m on joint 1)
# field: plant.friction.coulomb
# exit: 2
# expect: rated torque
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.5}
surface: {shape: plane, point: [0.45, 0.0, -0.45], normal: [0, 0, 1], stiffness: 1.0e4}
task:
  duration: 0.2
  force: {profile: ramp, start: 2.0, end: 10.0, duration: 0.1}
  path: {profile: line, start: [0.0], end: [0.05]}
simulation: {mode: sampled, control_rate: 1000}
plant: {friction: {coulomb: [60.0, 1.0]}}
