# Contact transitions (issue 9, item 3): the plane has a 2 cm gap across the path (no surface
# for 0.04 m < x_c1 < 0.06 m), so the tool loses contact for about a second (10 cm in 10 s)
# and meets the far edge again. Unknown stiffness: the generator holds its depth while no force is
# measured after a loss under a wanted force (docs/derivation.md, "the generator without
# contact"), so it does not wind up in the gap and the re-contact force is about the wanted
# one. metrics.json: contact_lost_time, contact_losses, recontact_force_peak.
name: ur5-plane-gap
seed: 0
robot: {model: ur5, payload: 0.5}
surface:
  shape: plane
  point: [0.45, 0.1, 0.40]
  normal: [0, 0, 1]
  stiffness: 1.0e4
  gaps: [{from: 0.04, to: 0.06}]
task:
  duration: 10.0
  force: {profile: constant, value: 10.0}
  path: {profile: line, start: [0.0, 0.0], end: [0.1, 0.0]}
controller:
  type: adaptive_decentralized
  stiffness: unknown
  generator: {lambda_f: 1.0, variant: estimated_stiffness, stiffness_guess: 1.0e4}
sensors: {force: {noise_std: 0.05, cutoff_hz: 100.0, delay_steps: 1}}
plant: {disturbance: {constant: 0.2, position: 0.05, velocity: 0.02}}
simulation: {mode: sampled, control_rate: 1000, physics_dt: 0.001}
