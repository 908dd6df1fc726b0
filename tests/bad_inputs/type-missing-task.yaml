# no task
# field: task
# exit: 2
name: bad-input
seed: 0
robot: {model: planar2, payload: 0.5}
surface: {shape: plane, point: [0.45, 0.0, -0.45], normal: [0, 0, 1], stiffness: 1.0e4}
