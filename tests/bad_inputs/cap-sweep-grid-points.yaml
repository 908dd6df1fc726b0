# a grid of 10^6 points under 2 controllers: refused before any point is built
# field: grid
# exit: 2
# expect: at most 100,000 runs
# argv: sweep {case} --quiet --workers 1
base: base.yaml
grid: {surface.stiffness: [1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0, 9000.0, 10000.0], task.duration: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], robot.payload: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], seed: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9], surface.point.0: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], task.force.end: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
controllers: [pd, pid]
